// The waypoint planner: click to add, drag to move, a handle on each leg to insert, delete and
// reorder in the list, undo/redo; per-waypoint depth, speed, sensors and hold; length, duration and
// energy as it is edited; errors shown at their waypoint's field. Owns its list and map layers.
import { L } from '../leaflet.js';
import { h, fmt, fmtDuration, download, readFileText } from '../dom.js';
import { vehicleColor } from '../colors.js';
import {
  emptyPlan, appendWaypoint, insertWaypoint, moveWaypoint, removeWaypoint, reorderWaypoint, updateWaypoint,
  checkPlan, planBudget, toMissionJson, fromMissionJson, parseFieldPath, DEFAULT_HOLD,
} from '../model/plan.js';
import { planToGeoJson, planFromGeoJson, planFromQgc } from '../model/plan-files.js';
import { createHistory, push, undo, redo, canUndo, canRedo } from '../model/history.js';
import { SAM, BATTERY_RESERVE_FRACTION, modelFrom } from '../model/vehicle.js';

/** Inputs of a waypoint row: key, the plan field it edits, label, unit. */
const NUMBER_FIELDS = [
  { key: 'depth', field: 'depth_m', label: 'Depth', unit: 'm', step: '0.1' },
  { key: 'speed', field: 'speed_mps', label: 'Speed', unit: 'm/s', step: '0.1' },
];
/** Where each gateway field path shows its message in a row. */
const ERROR_SLOT = { depth_m: 'depth', speed_mps: 'speed', sensors: 'sensors', hold: 'hold', 'hold.duration_s': 'hold', 'hold.radius_m': 'hold', lat: 'position', lon: 'position' };

const parseNumber = (text) => (String(text).trim() === '' ? NaN : Number(text));

export function mountPlanEditor({ root, map, fleet, api, tools, onChange }) {
  /** Each vehicle's own figures (GET /api/vehicles/{id}/limits), once the gateway gave them. */
  const models = new Map();
  async function loadModel(id) {
    if (!id || models.has(id) || !api?.offers('get', '/api/vehicles/{id}/limits')) return;
    const res = await api.limits(id);
    if (!res.ok) return;
    models.set(id, modelFrom(res.body));
    if (fleet.selectedId() === id) renderStats();
  }
  let history = createHistory(emptyPlan());
  let selected = null;
  let errors = new Map(); // "index:slot" -> message, or "plan" -> message
  const plan = () => history.present;

  // --- controls ---
  const addButton = h('button', { type: 'button', class: 'tool', dataset: { testid: 'add-waypoints-tool' }, 'aria-pressed': 'false' }, 'Add waypoints');
  const undoButton = h('button', { type: 'button', dataset: { testid: 'undo-button' }, title: 'Undo (Ctrl+Z)', onclick: () => doUndo() }, 'Undo');
  const redoButton = h('button', { type: 'button', dataset: { testid: 'redo-button' }, title: 'Redo (Ctrl+Y)', onclick: () => doRedo() }, 'Redo');
  const centreButton = h('button', {
    type: 'button', dataset: { testid: 'add-at-centre-button' }, title: 'Add a waypoint where the map is centred (pan with the arrow keys)',
    onclick: () => {
      const c = map.getCenter();
      change(appendWaypoint(plan(), c.lat, c.lng), plan().waypoints.length);
    },
  }, 'Add at map centre');
  const clearButton = h('button', { type: 'button', dataset: { testid: 'new-plan-button' }, onclick: () => change(emptyPlan()) }, 'New plan');
  const nameInput = h('input', { id: 'plan-name', type: 'text', maxlength: 64, dataset: { testid: 'plan-name' } });
  nameInput.addEventListener('change', () => change({ ...plan(), plan_id: nameInput.value.trim() }));
  const saveButton = h('button', { type: 'button', dataset: { testid: 'save-geojson-button' }, onclick: () => save() }, 'Save GeoJSON');
  const fileInput = h('input', { id: 'plan-file', type: 'file', accept: '.geojson,.json,.plan', dataset: { testid: 'plan-file-input' } });
  fileInput.addEventListener('change', () => load(fileInput.files[0]));
  const fileNote = h('p', { class: 'note', dataset: { testid: 'plan-file-note' }, 'aria-live': 'polite' });
  const list = h('ol', { class: 'waypoint-list', dataset: { testid: 'waypoint-list' }, 'aria-label': 'Waypoints' });
  const empty = h('p', { class: 'note', dataset: { testid: 'waypoint-list-empty' } }, 'No waypoints: press “Add waypoints” and click the map.');
  const stats = h('dl', { class: 'plan-stats', dataset: { testid: 'plan-stats' } });
  const problems = h('ul', { class: 'problems', dataset: { testid: 'plan-problems' }, 'aria-live': 'polite' });
  root.append(
    h('div', { class: 'button-row' }, addButton, centreButton, undoButton, redoButton, clearButton),
    h('div', { class: 'field-row' }, h('label', { for: 'plan-name' }, 'Plan name'), nameInput),
    empty, list, stats, problems,
    h('div', { class: 'button-row files' }, saveButton, h('label', { for: 'plan-file', class: 'file-label' }, 'Load GeoJSON or QGC .plan'), fileInput),
    fileNote,
  );

  // --- map ---
  const group = L.layerGroup().addTo(map);
  const line = L.polyline([], { weight: 3, className: 'plan-line' });
  const transit = L.polyline([], { weight: 2, dashArray: '4 6', interactive: false, className: 'plan-transit' }).addTo(group);
  const labels = L.layerGroup().addTo(group);
  let editing = false;

  tools.register('add-waypoints', {
    button: addButton,
    start: () => map.getContainer().classList.add('tool-active'),
    stop: () => map.getContainer().classList.remove('tool-active'),
    click(latlng) {
      change(appendWaypoint(plan(), latlng.lat, latlng.lng));
      selected = plan().waypoints.length - 1;
      render();
      return true;
    },
  });

  // Geoman edits its own copy of the line; each edit becomes a step of the plan, and the map is
  // drawn again from the plan once the pointer is up (redrawing mid-drag would end the drag).
  const indexOf = (e) => (Array.isArray(e.indexPath) ? e.indexPath[e.indexPath.length - 1] : e.indexPath);
  let pointerDown = false;
  let mapStale = false;
  const redrawIfStale = () => {
    if (mapStale && !pointerDown) {
      mapStale = false;
      drawMap();
    }
  };
  map.getContainer().addEventListener('pointerdown', () => {
    pointerDown = true;
  }, true);
  document.addEventListener('pointerup', () => {
    pointerDown = false;
    setTimeout(redrawIfStale, 0);
  }, true);
  function fromMap(next, index) {
    change(next, index, { redrawMap: false });
    mapStale = true;
    setTimeout(redrawIfStale, 0);
  }
  line.on('pm:markerdragend', (e) => {
    const i = indexOf(e);
    const ll = line.getLatLngs()[i];
    if (ll) fromMap(moveWaypoint(plan(), i, ll.lat, ll.lng), i);
  });
  line.on('pm:vertexadded', (e) => {
    const i = indexOf(e);
    fromMap(insertWaypoint(plan(), i, e.latlng.lat, e.latlng.lng), i);
  });
  line.on('pm:vertexremoved', (e) => fromMap(removeWaypoint(plan(), indexOf(e)), null));
  line.on('pm:vertexclick', (e) => {
    selected = indexOf(e);
    render({ redrawMap: false });
    tagHandles();
  });

  function drawMap() {
    const p = plan();
    const v = fleet.selected();
    const color = v ? vehicleColor(v.id) : '#1f5fa8';
    const latlngs = p.waypoints.map((w) => [w.lat, w.lon]);
    if (editing) {
      line.pm.disable();
      editing = false;
    }
    line.setStyle({ color });
    line.setLatLngs(latlngs);
    if (latlngs.length && !group.hasLayer(line)) line.addTo(group);
    if (!latlngs.length && group.hasLayer(line)) group.removeLayer(line);
    if (latlngs.length) {
      line.pm.enable({ allowSelfIntersection: true, draggable: false, snappable: false, removeVertexOn: 'contextmenu', hideMiddleMarkers: latlngs.length < 2 });
      editing = true;
      tagHandles();
    }
    transit.setStyle({ color });
    transit.setLatLngs(v && Number.isFinite(v.lat) && latlngs.length ? [[v.lat, v.lon], latlngs[0]] : []);
    labels.clearLayers();
    p.waypoints.forEach((w, i) => {
      const cls = `waypoint-label${i === selected ? ' selected' : ''}${hasError(i) ? ' error' : ''}`;
      L.marker([w.lat, w.lon], {
        interactive: false, keyboard: false,
        icon: L.divIcon({ className: 'waypoint-label-icon', html: `<span class="${cls}" style="border-color:${color}">${i + 1}</span>`, iconSize: [0, 0] }),
      }).addTo(labels);
    });
  }

  // The editing handles get test ids and names: vertices are waypoints, middle handles insert on a
  // leg. Geoman keeps its handles in `pm._markers` and `pm._markerGroup` (no public accessor).
  function tagHandles() {
    const markers = line.pm._markers ?? [];
    markers.flat().forEach((m, i) => {
      const el = m.getElement?.();
      if (!el) return;
      el.dataset.testid = `waypoint-handle-${i}`;
      el.setAttribute('aria-label', `Waypoint ${i + 1}: drag to move`);
      el.classList.toggle('selected', i === selected);
    });
    const lls = line.getLatLngs();
    (line.pm._markerGroup?.getLayers() ?? []).forEach((m) => {
      const el = m.getElement?.();
      if (!el || !el.classList.contains('marker-icon-middle')) return;
      const p = m.getLatLng();
      let best = 0;
      let bestD = Infinity;
      for (let i = 0; i + 1 < lls.length; i += 1) {
        const d = map.distance(p, [(lls[i].lat + lls[i + 1].lat) / 2, (lls[i].lng + lls[i + 1].lng) / 2]);
        if (d < bestD) [best, bestD] = [i, d];
      }
      el.dataset.testid = `leg-handle-${best}`;
      el.setAttribute('aria-label', `Insert a waypoint between ${best + 1} and ${best + 2}`);
    });
  }

  // --- list ---
  function hasError(i) {
    return [...errors.keys()].some((k) => k.startsWith(`${i}:`));
  }

  function errorSpan(i, slot) {
    return h('span', { class: 'field-error', id: `wp-${i}-${slot}-error`, dataset: { testid: `waypoint-${i}-${slot}-error` }, role: 'alert' });
  }

  function buildRow(i) {
    const n = i + 1;
    const row = h('li', { class: 'waypoint', dataset: { testid: `waypoint-${i}`, index: String(i) } });
    const selectButton = h('button', { type: 'button', class: 'wp-select', dataset: { testid: `waypoint-${i}-select` }, onclick: () => select(i) }, `#${n}`);
    const position = h('span', { class: 'wp-position', dataset: { testid: `waypoint-${i}-position` } });
    const up = h('button', { type: 'button', class: 'icon', 'aria-label': `Move waypoint ${n} up`, dataset: { testid: `waypoint-${i}-up` }, onclick: () => change(reorderWaypoint(plan(), i, i - 1), i - 1) }, '↑');
    const down = h('button', { type: 'button', class: 'icon', 'aria-label': `Move waypoint ${n} down`, dataset: { testid: `waypoint-${i}-down` }, onclick: () => change(reorderWaypoint(plan(), i, i + 1), i + 1) }, '↓');
    const del = h('button', { type: 'button', class: 'icon', 'aria-label': `Delete waypoint ${n}`, dataset: { testid: `waypoint-${i}-delete` }, onclick: () => change(removeWaypoint(plan(), i), null) }, '✕');
    row.append(h('div', { class: 'wp-head' }, selectButton, position, errorSpan(i, 'position'), h('span', { class: 'spacer' }), up, down, del));
    const fields = h('div', { class: 'wp-fields' });
    row.inputs = {};
    for (const f of NUMBER_FIELDS) {
      const id = `wp-${i}-${f.key}`;
      const input = h('input', {
        id, type: 'number', step: f.step, inputmode: 'decimal', dataset: { testid: `waypoint-${i}-${f.key}` },
        'aria-label': `${f.label} of waypoint ${n}, ${f.unit}`, 'aria-describedby': `${id}-error`,
      });
      input.addEventListener('change', () => change(updateWaypoint(plan(), i, { [f.field]: parseNumber(input.value) }), i));
      row.inputs[f.key] = input;
      fields.append(h('label', { class: 'wp-field' }, h('span', { 'aria-hidden': 'true' }, `${f.label} (${f.unit})`), input), errorSpan(i, f.key));
    }
    const sensors = h('span', { class: 'wp-sensors', role: 'group', 'aria-label': `Sensors on the leg to waypoint ${n}` });
    row.sensorBoxes = {};
    for (const name of SAM.sensors) {
      const box = h('input', { type: 'checkbox', dataset: { testid: `waypoint-${i}-sensor-${name}` } });
      box.addEventListener('change', () => {
        const now = new Set(plan().waypoints[i].sensors);
        if (box.checked) now.add(name);
        else now.delete(name);
        change(updateWaypoint(plan(), i, { sensors: SAM.sensors.filter((s) => now.has(s)) }), i);
      });
      row.sensorBoxes[name] = box;
      sensors.append(h('label', {}, box, ` ${name}`));
    }
    fields.append(sensors, errorSpan(i, 'sensors'));
    const hold = h('input', { type: 'checkbox', dataset: { testid: `waypoint-${i}-hold` }, 'aria-label': `Hold station at waypoint ${n}` });
    const duration = h('input', { type: 'number', step: '1', min: '1', placeholder: 'until stopped', dataset: { testid: `waypoint-${i}-hold-duration` }, 'aria-label': `Hold duration at waypoint ${n}, s`, 'aria-describedby': `wp-${i}-hold-error` });
    const radius = h('input', { type: 'number', step: '1', dataset: { testid: `waypoint-${i}-hold-radius` }, 'aria-label': `Hold radius at waypoint ${n}, m`, 'aria-describedby': `wp-${i}-hold-error` });
    hold.addEventListener('change', () => change(updateWaypoint(plan(), i, { hold: hold.checked ? { ...DEFAULT_HOLD } : null }), i));
    const holdChanged = () => change(updateWaypoint(plan(), i, {
      hold: { duration_s: duration.value.trim() === '' ? null : parseNumber(duration.value), radius_m: parseNumber(radius.value) },
    }), i);
    duration.addEventListener('change', holdChanged);
    radius.addEventListener('change', holdChanged);
    row.hold = { hold, duration, radius };
    fields.append(h('span', { class: 'wp-hold' },
      h('label', {}, hold, ' hold'),
      h('label', {}, h('span', { 'aria-hidden': 'true' }, 'for (s)'), duration),
      h('label', {}, h('span', { 'aria-hidden': 'true' }, 'within (m)'), radius)), errorSpan(i, 'hold'));
    row.append(fields);
    return row;
  }

  function setValue(input, value) {
    if (document.activeElement === input) return;
    const text = Number.isFinite(value) ? String(value) : '';
    if (input.value !== text) input.value = text;
  }

  function renderList() {
    const p = plan();
    while (list.children.length > p.waypoints.length) list.lastChild.remove();
    while (list.children.length < p.waypoints.length) list.append(buildRow(list.children.length));
    empty.hidden = p.waypoints.length > 0;
    p.waypoints.forEach((w, i) => {
      const row = list.children[i];
      row.classList.toggle('selected', i === selected);
      row.querySelector('.wp-select').setAttribute('aria-pressed', String(i === selected));
      const pos = row.querySelector('.wp-position');
      pos.textContent = `${w.lat.toFixed(6)}, ${w.lon.toFixed(6)}`;
      pos.dataset.lat = String(w.lat);
      pos.dataset.lon = String(w.lon);
      setValue(row.inputs.depth, w.depth_m);
      setValue(row.inputs.speed, w.speed_mps);
      for (const [name, box] of Object.entries(row.sensorBoxes)) box.checked = w.sensors.includes(name);
      row.hold.hold.checked = Boolean(w.hold);
      row.hold.duration.disabled = !w.hold;
      row.hold.radius.disabled = !w.hold;
      setValue(row.hold.duration, w.hold?.duration_s ?? NaN);
      setValue(row.hold.radius, w.hold?.radius_m ?? NaN);
      row.querySelector(`[data-testid="waypoint-${i}-up"]`).disabled = i === 0;
      row.querySelector(`[data-testid="waypoint-${i}-down"]`).disabled = i === p.waypoints.length - 1;
      for (const slot of ['position', 'depth', 'speed', 'sensors', 'hold']) {
        const msg = errors.get(`${i}:${slot}`) ?? '';
        const span = row.querySelector(`[data-testid="waypoint-${i}-${slot}-error"]`);
        span.textContent = msg;
        span.hidden = !msg;
        const input = slot === 'depth' || slot === 'speed' ? row.inputs[slot] : null;
        if (input) input.setAttribute('aria-invalid', String(Boolean(msg)));
      }
    });
  }

  function renderStats() {
    const v = fleet.selected();
    const start = v && Number.isFinite(v.lat) ? { lat: v.lat, lon: v.lon } : null;
    const model = (v && models.get(v.id)) ?? SAM;
    stats.dataset.model = model === SAM ? 'sam' : v.id;
    const b = planBudget(plan(), { start, model, batteryFraction: v?.battery_fraction });
    const battery = Number.isFinite(b.battery_left_fraction)
      ? `${(b.battery_used_fraction * 100).toFixed(1)} % of the battery; ${(b.battery_left_fraction * 100).toFixed(0)} % left after`
      : `${(b.battery_used_fraction * 100).toFixed(1)} % of a full battery`;
    const short = Number.isFinite(b.battery_left_fraction) && b.battery_left_fraction < BATTERY_RESERVE_FRACTION;
    const items = [
      ['length', 'Length', `${fmt(b.length_m, 0, 'm')}${start ? ` + ${fmt(b.transit_m, 0, 'm')} from ${v.id}` : ''}`],
      ['duration', 'Duration', `${fmtDuration(b.duration_s)}${b.holdsUntilStopped ? ' + holds until stopped' : ''}`],
      ['energy', 'Energy', `${fmt(b.energy_wh, 1, 'Wh')}: ${battery}`],
    ];
    stats.replaceChildren(...items.flatMap(([key, label, text]) => [h('dt', {}, label), h('dd', { dataset: { testid: `plan-${key}` } }, text)]));
    stats.dataset.lengthM = b.length_m.toFixed(1);
    stats.dataset.durationS = b.duration_s.toFixed(0);
    stats.classList.toggle('warning', short);
    if (short) stats.append(h('dd', { class: 'warning', dataset: { testid: 'plan-battery-warning' } }, `Leaves less than the ${BATTERY_RESERVE_FRACTION * 100} % reserve`));
  }

  function renderProblems() {
    const local = checkPlan(plan()).filter((p) => p.field === 'plan_id' || p.field === 'waypoints');
    const general = errors.get('plan');
    problems.replaceChildren(...local.map((p) => h('li', {}, p.message)), ...(general ? [h('li', { class: 'error', dataset: { testid: 'plan-error' } }, general)] : []));
  }

  function render({ redrawMap = true } = {}) {
    if (document.activeElement !== nameInput) nameInput.value = plan().plan_id;
    undoButton.disabled = !canUndo(history);
    redoButton.disabled = !canRedo(history);
    renderList();
    renderStats();
    renderProblems();
    if (redrawMap) drawMap();
  }

  function change(next, select_ = selected, { redrawMap = true } = {}) {
    if (next === plan()) return;
    history = push(history, next);
    errors = localErrors(next);
    selected = select_ !== null && select_ >= 0 && select_ < next.waypoints.length ? select_ : null;
    render({ redrawMap });
    onChange?.();
  }

  function localErrors(p) {
    const out = new Map();
    for (const problem of checkPlan(p)) {
      const { index, field } = parseFieldPath(problem.field);
      if (index !== null) out.set(`${index}:${ERROR_SLOT[field] ?? 'position'}`, problem.message);
    }
    return out;
  }

  function select(i) {
    selected = i;
    render();
  }

  function doUndo() {
    history = undo(history);
    errors = localErrors(plan());
    if (selected !== null && selected >= plan().waypoints.length) selected = null;
    render();
    onChange?.();
  }

  function doRedo() {
    history = redo(history);
    errors = localErrors(plan());
    render();
    onChange?.();
  }

  function save() {
    download(`${plan().plan_id || 'plan'}.geojson`, JSON.stringify(planToGeoJson(plan()), null, 2));
  }

  async function load(file) {
    if (!file) return;
    try {
      const text = await readFileText(file);
      const json = JSON.parse(text);
      const defaults = plan().waypoints[plan().waypoints.length - 1] ?? undefined;
      const { plan: loaded, notes } = json.fileType === 'Plan'
        ? planFromQgc(json, { defaults, plan_id: file.name.replace(/\.[^.]+$/, '') })
        : planFromGeoJson(json, { defaults, plan_id: file.name.replace(/\.[^.]+$/, '') });
      change(loaded, null);
      fileNote.textContent = `Loaded ${loaded.waypoints.length} waypoints from ${file.name}${notes.length ? `: ${notes.join('; ')}` : ''}`;
      if (loaded.waypoints.length) map.fitBounds(loaded.waypoints.map((w) => [w.lat, w.lon]), { maxZoom: 19, padding: [40, 40] });
    } catch (err) {
      fileNote.textContent = `Could not load ${file.name}: ${err.message}`;
    }
    fileInput.value = '';
  }

  fleet.on('select', (id) => {
    render();
    loadModel(id);
  });
  fleet.on('vehicle', (v) => {
    if (v.id === fleet.selectedId()) {
      loadModel(v.id);
      renderStats();
      transit.setLatLngs(Number.isFinite(v.lat) && plan().waypoints.length ? [[v.lat, v.lon], [plan().waypoints[0].lat, plan().waypoints[0].lon]] : []);
    }
  });
  render();

  return {
    /** The plan as the gateway takes it, or null (with the problems shown) when it has obvious errors. */
    missionJson() {
      errors = localErrors(plan());
      render();
      return checkPlan(plan()).length ? null : toMissionJson(plan());
    },
    plan,
    /** The plan's JSON as it stands (null when empty), without showing its problems. */
    draftJson: () => (plan().waypoints.length ? toMissionJson(plan()) : null),
    fromJson: fromMissionJson,
    /** Show the gateway's 422 at its waypoint and field (or for the whole plan). */
    showError(field, message) {
      errors = new Map();
      const { index, field: f } = parseFieldPath(field);
      if (index !== null) {
        errors.set(`${index}:${ERROR_SLOT[f] ?? 'position'}`, message);
        selected = index;
      } else {
        errors.set('plan', field ? `${field}: ${message}` : message);
      }
      render();
      const target = index !== null ? list.querySelector(`[data-testid="waypoint-${index}-${ERROR_SLOT[f] ?? 'position'}-error"]`) : null;
      target?.scrollIntoView({ block: 'nearest' });
    },
    clearErrors() {
      errors = localErrors(plan());
      render();
    },
    /** Replace the plan (e.g. with the vehicle's), as one undoable step. */
    load(p) {
      change(p, null);
    },
    undo: doUndo,
    redo: doRedo,
    /** Delete the selected waypoint; false when none is selected. */
    deleteSelected() {
      if (selected === null) return false;
      change(removeWaypoint(plan(), selected), null);
      return true;
    },
    setVisible(visible) {
      if (visible) group.addTo(map);
      else group.remove();
    },
  };
}
