// Events: the gateway's audit trail (every command and plan, refused or not) and the vehicles' own
// events, newest first, filterable by vehicle and severity. Polls the trail, hears vehicle events live.
import { h, fmtClock } from '../dom.js';
import { fromAudit, fromVehicle, filterEvents, SEVERITIES } from '../model/events.js';

/** How often the audit trail is polled, ms (the live stream brings entries sooner). */
const POLL_MS = 3000;
/** Events kept on the page. */
const KEPT = 2000;
const SHOWN = 200;

export function mountEvents({ root, fleet, api }) {
  const events = [];
  let afterId = 0;
  const vehicle = h('select', { id: 'events-vehicle', dataset: { testid: 'events-vehicle-filter' } }, h('option', { value: '' }, 'all vehicles'));
  const severity = h('select', { id: 'events-severity', dataset: { testid: 'events-severity-filter' } },
    ...SEVERITIES.map((s) => h('option', { value: s }, `${s} and worse`)));
  const list = h('ol', { class: 'event-list', dataset: { testid: 'event-list' }, tabindex: '0', 'aria-label': 'Events, newest first' });
  root.append(h('div', { class: 'field-row' },
    h('label', { for: 'events-vehicle' }, 'Vehicle'), vehicle,
    h('label', { for: 'events-severity' }, 'Severity'), severity), list);
  vehicle.addEventListener('change', render);
  severity.addEventListener('change', render);

  function add(e) {
    events.push(e);
    if (events.length > KEPT) events.splice(0, events.length - KEPT);
  }

  function render() {
    const shown = filterEvents(events, { vehicle: vehicle.value, minSeverity: severity.value }).slice(0, SHOWN);
    list.replaceChildren(...shown.map((e) => h('li', { dataset: { severity: e.severity, source: e.source, vehicle: e.vehicle_id } },
      h('time', {}, fmtClock(e.time_unix_s)), ' ', h('span', { class: `severity severity-${e.severity}` }, e.severity), ' ',
      h('span', { class: 'event-vehicle' }, e.vehicle_id || 'gateway'), ' ', e.text)));
  }

  /** An entry seen before, now with its outcome (a command is streamed when sent and when answered). */
  function updateAudit(entry) {
    const key = fromAudit(entry).key;
    const i = events.findIndex((e) => e.key === key);
    if (i < 0) return false;
    events[i] = fromAudit(entry);
    render();
    return true;
  }

  function addAudit(entries) {
    for (const entry of entries.filter((e) => e.id <= afterId)) updateAudit(entry);
    const fresh = entries.filter((entry) => entry.id > afterId);
    if (!fresh.length) return;
    for (const entry of fresh) add(fromAudit(entry));
    afterId = fresh[fresh.length - 1].id;
    render();
  }

  async function poll() {
    const res = await api.events(afterId);
    if (res.ok && Array.isArray(res.body)) addAudit(res.body);
  }

  // A gateway that streams its audit trail ({type: "audit", entry}) spares the polling its wait.
  // An entry that does not follow the last one seen means some were missed: fetch them.
  fleet.on('audit', (msg) => {
    const id = msg.entry?.id;
    if (!Number.isInteger(id)) return;
    if (id <= afterId) updateAudit(msg.entry);
    else if (id === afterId + 1) addAudit([msg.entry]);
    else poll();
  });
  fleet.on('event', ({ event, seq }) => {
    add(fromVehicle(event, seq));
    render();
  });
  fleet.on('vehicle', (v) => {
    if (![...vehicle.options].some((o) => o.value === v.id)) {
      vehicle.append(h('option', { value: v.id }, v.id));
    }
  });
  return {
    start() {
      poll();
      setInterval(poll, POLL_MS);
    },
    /** Fetch the trail now (after the operator did something). */
    refresh: poll,
  };
}
