// The fleet panel: every vehicle in a list (select one to plan and command it) and the selected
// vehicle's status: link, mode, depth, altitude, speed, battery, behaviour, plan, progress, phase.
import { h, fmt } from '../dom.js';
import { vehicleColor } from '../colors.js';
import { describePoint, shortHash } from '../model/mission-status.js';

function linkAge(v, nowS) {
  if (!Number.isFinite(v.last_seen_unix_s)) return '–';
  const age = Math.max(0, nowS - v.last_seen_unix_s);
  return age < 1 ? 'now' : `${age.toFixed(0)} s ago`;
}

export function mountFleetPanel({ listEl, statusEl, fleet }) {
  const items = new Map();

  function renderItem(v) {
    let item = items.get(v.id);
    if (!item) {
      const button = h('button', { type: 'button', class: 'vehicle-button', dataset: { testid: `vehicle-${v.id}`, vehicle: v.id }, onclick: () => fleet.select(v.id) });
      item = h('li', {}, button);
      item.button = button;
      items.set(v.id, item);
      const after = [...items.keys()].sort().indexOf(v.id);
      listEl.insertBefore(item, listEl.children[after] ?? null);
    }
    const mode = v.online ? v.mode : 'offline';
    item.button.replaceChildren(
      h('span', { class: 'swatch', style: `background:${vehicleColor(v.id)}`, 'aria-hidden': 'true' }),
      h('span', { class: 'id' }, v.id),
      h('span', { class: `mode mode-${mode}` }, mode),
    );
    item.button.setAttribute('aria-pressed', String(fleet.selectedId() === v.id));
  }

  const rows = [
    ['link', 'Link', (v, now) => (v.online ? `online, ${linkAge(v, now)}` : `offline, last ${linkAge(v, now)}`)],
    ['mode', 'Mode', (v) => v.mode ?? '–'],
    ['depth', 'Depth', (v) => fmt(v.depth_m, 1, 'm')],
    ['altitude', 'Altitude', (v) => fmt(v.altitude_m, 1, 'm')],
    ['speed', 'Speed', (v) => fmt(v.speed_mps, 2, 'm/s')],
    ['heading', 'Heading', (v) => fmt(v.heading_deg, 0, '°')],
    ['position-std', 'Position ±1σ', (v) => fmt(v.position_std_m, 1, 'm')],
    ['battery', 'Battery', (v) => (Number.isFinite(v.battery_fraction) ? `${(v.battery_fraction * 100).toFixed(0)} %` : '–')],
    ['behaviour', 'Behaviour', (v) => v.bt_tip ?? '–'],
    ['plan', 'Plan', (v) => (v.mission?.plan_id ? `${v.mission.plan_id} (rev ${v.mission.revision}, ${shortHash(v.mission.hash)})` : 'none')],
    ['mission-state', 'Mission', (v) => v.mission?.state ?? '–'],
    ['progress', 'Progress', (v) => (v.mission ? `${(v.mission.progress * 100).toFixed(0)} %` : '–')],
    ['phase', 'Phase / line', (v) => describePoint(v.mission?.current)],
  ];
  const heading = h('h3', { dataset: { testid: 'status-vehicle' } }, 'No vehicle selected');
  const dl = h('dl', { class: 'status-grid' });
  const cells = new Map();
  for (const [key, label] of rows) {
    const dd = h('dd', { dataset: { testid: `status-${key}` } }, '–');
    cells.set(key, dd);
    dl.append(h('dt', {}, label), dd);
  }
  const progress = h('progress', { max: 1, value: 0, dataset: { testid: 'status-progress-bar' }, 'aria-label': 'Mission progress' });
  statusEl.append(heading, dl, progress);

  function renderStatus() {
    const v = fleet.selected();
    if (!v) return;
    const now = Date.now() / 1000;
    heading.replaceChildren(h('span', { class: 'swatch', style: `background:${vehicleColor(v.id)}`, 'aria-hidden': 'true' }), ` ${v.id}`);
    heading.dataset.vehicle = v.id;
    for (const [key, , value] of rows) cells.get(key).textContent = value(v, now);
    cells.get('mode').dataset.mode = v.mode ?? '';
    cells.get('mission-state').dataset.state = v.mission?.state ?? 'none';
    cells.get('phase').dataset.phase = v.mission?.current?.type === 'phase' ? v.mission.current.name : (v.mission?.current?.type ?? '');
    progress.value = v.mission?.progress ?? 0;
  }

  fleet.on('vehicle', (v) => {
    renderItem(v);
    if (v.id === fleet.selectedId()) renderStatus();
  });
  fleet.on('select', () => {
    fleet.vehicles().forEach(renderItem);
    renderStatus();
  });
  setInterval(renderStatus, 1000);
}
