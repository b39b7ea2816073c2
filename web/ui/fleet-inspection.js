// A fleet inspection from the page: the farm as the inspection planner describes it, shared among
// the vehicles the operator ticks (the gateway's allocation, previewed first), created and started
// as one run, then followed: each vehicle's lines, stage and what it has flown, with pause, resume,
// stop and the confirmation of a proposed re-allocation, and a link to the run's report. Owns its
// panel; asks the gateway for the run every two seconds while one is shown; tells `onEnded` when
// the run it follows completes or is stopped.
import { h, fmtDuration } from '../dom.js';
import { vehicleColor } from '../colors.js';
import { describeVehicles } from '../model/fleet-run.js';

/** How often a shown run is read again, ms. */
const POLL_MS = 2000;
const COMMANDS = [
  { command: 'pause', label: 'Pause all' },
  { command: 'resume', label: 'Resume all' },
  { command: 'stop', label: 'Stop all', confirm: 'Stop the fleet inspection? Every vehicle ends its plan where it is.' },
  { command: 'reallocate', label: 'Confirm re-allocation' },
];

export function mountFleetInspection({ root, fleet, api, confirm, inspection, onDone, onEnded }) {
  const picks = h('fieldset', { class: 'fleet-picks', dataset: { testid: 'fleet-vehicles' } }, h('legend', {}, 'Vehicles'));
  const boxes = new Map();
  const note = h('p', { class: 'note', dataset: { testid: 'fleet-note' }, 'aria-live': 'polite' },
    'Describe the farm in the Farm inspection tab, tick the vehicles, then share its lines.');
  const shareButton = h('button', { type: 'button', dataset: { testid: 'fleet-share' }, onclick: () => share() }, 'Share lines');
  const startButton = h('button', { type: 'button', dataset: { testid: 'fleet-start' }, disabled: true, onclick: () => start() }, 'Create and start');
  const stateEl = h('p', { class: 'fleet-state', dataset: { testid: 'fleet-state' }, 'aria-live': 'polite' });
  const list = h('ul', { class: 'fleet-shares', dataset: { testid: 'fleet-shares' } });
  const commandRow = h('div', { class: 'button-row' });
  const commandButtons = new Map();
  for (const c of COMMANDS) {
    const button = h('button', { type: 'button', dataset: { testid: `fleet-${c.command}` }, disabled: true }, c.label);
    button.addEventListener('click', () => command(c));
    commandButtons.set(c.command, button);
    commandRow.append(button);
  }
  const reportLink = h('a', { dataset: { testid: 'fleet-report' }, target: '_blank', rel: 'noopener', hidden: true });
  root.append(picks, note, h('div', { class: 'button-row' }, shareButton, startButton), stateEl, list, commandRow, h('p', {}, reportLink));

  let request = null; // the body last previewed
  let runId = null;
  let timer = null;
  let endedTold = null; // the run whose end was told to onEnded

  function addVehicle(v) {
    if (boxes.has(v.id)) return;
    const id = `fleet-pick-${v.id}`;
    const box = h('input', { type: 'checkbox', id, dataset: { testid: id } });
    box.addEventListener('change', () => { request = null; startButton.disabled = true; });
    boxes.set(v.id, box);
    picks.append(h('label', { for: id, class: 'fleet-pick' }, box, ` ${v.id}`));
  }
  fleet.vehicles().forEach(addVehicle);
  fleet.on('vehicle', addVehicle);

  function chosen() {
    return [...boxes].filter(([, box]) => box.checked).map(([id]) => id);
  }

  function show(run) {
    const makespan = Number.isFinite(run.makespan_s) ? `, about ${fmtDuration(run.makespan_s)} by the gateway's model` : '';
    stateEl.textContent = `${run.id ?? ''}: ${run.state}${makespan}`;
    stateEl.dataset.state = run.state;
    list.replaceChildren(...describeVehicles(run).map((v) => h('li', { dataset: { testid: `fleet-share-${v.id}` }, style: `border-left: 4px solid ${vehicleColor(v.id)}` }, v.text)));
    if (run.reallocation) {
      const shares = run.reallocation.shares.map((s) => `${s.vehicle_id} ${s.lines.join(', ')}`).join('; ');
      list.append(h('li', { dataset: { testid: 'fleet-reallocation' } }, `Proposed: lines ${run.reallocation.lines.join(', ')} to ${shares}`));
    }
    const live = run.state === 'running' || run.state === 'paused';
    commandButtons.get('pause').disabled = run.state !== 'running';
    commandButtons.get('resume').disabled = run.state !== 'paused';
    commandButtons.get('stop').disabled = !live;
    commandButtons.get('reallocate').disabled = !(live && run.reallocation);
    if (runId && run.id === runId) {
      reportLink.href = `report.html?id=${encodeURIComponent(runId)}`;
      reportLink.replaceChildren(`Report of ${runId}`, h('span', { class: 'visually-hidden' }, ' (opens in a new tab)'));
      reportLink.hidden = false;
    }
    if (!live && run.state !== 'planned') {
      stopPolling();
      if (runId && run.id === runId && endedTold !== runId) {
        endedTold = runId;
        onEnded?.(runId);
      }
    }
  }

  function body() {
    const plan = inspection.missionJson();
    if (!plan) {
      note.textContent = 'Describe the farm first (Farm inspection tab).';
      return null;
    }
    const vehicles = chosen();
    if (!vehicles.length) {
      note.textContent = 'Tick at least one vehicle.';
      return null;
    }
    return { plan_id: plan.plan_id, inspection: plan.inspection, vehicles };
  }

  async function share() {
    const b = body();
    if (!b) return;
    const res = await api.previewFleetInspection(b);
    if (!res.ok) {
      note.textContent = `Cannot share the lines: ${res.error}`;
      request = null;
      startButton.disabled = true;
      return;
    }
    request = b;
    note.textContent = `Shared among ${b.vehicles.length} vehicle${b.vehicles.length > 1 ? 's' : ''}; nothing is sent until you start.`;
    show(res.body);
    startButton.disabled = false;
  }

  async function start() {
    if (!request) return;
    const created = await api.createFleetInspection(request);
    if (!created.ok) {
      note.textContent = `Not created: ${created.error}`;
      return;
    }
    runId = created.body.id;
    show(created.body);
    const started = await api.fleetCommand(runId, 'start');
    note.textContent = started.ok ? `Fleet inspection ${runId} started.` : `Created, not started: ${started.error}`;
    startButton.disabled = true;
    request = null;
    if (started.ok) show(started.body.run);
    startPolling();
    onDone?.();
  }

  async function command(c) {
    if (!runId) return;
    if (c.confirm && !(await confirm(c.confirm))) return;
    const res = await api.fleetCommand(runId, c.command);
    if (!res.ok) {
      note.textContent = `${c.label}: ${res.error}`;
      return;
    }
    const refused = res.body.vehicles.filter((v) => !v.accepted);
    note.textContent = `${c.label}: done${refused.length ? `; not carried out by ${refused.map((v) => `${v.vehicle_id} (${v.detail})`).join(', ')}` : ''}.`;
    show(res.body.run);
    onDone?.();
  }

  async function poll() {
    if (!runId) return;
    const res = await api.fleetInspection(runId);
    if (res.ok) show(res.body);
  }

  function startPolling() {
    stopPolling();
    timer = setInterval(poll, POLL_MS);
  }

  function stopPolling() {
    if (timer) clearInterval(timer);
    timer = null;
  }
}
