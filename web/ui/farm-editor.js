// The inspection planner: the farm described on the map (the first line's two end buoys, then
// lines, spacing, buoys per line and rope depth) or imported as GeoJSON, drawn as it is edited,
// and the path the vehicle will fly previewed by the gateway. Owns its form and map layers.
import { L } from '../leaflet.js';
import { h, fmt, fmtDuration, readFileText, download } from '../dom.js';
import { vehicleColor } from '../colors.js';
import {
  priorFromEndBuoys, priorGeometry, endBuoysOfPrior, priorFromGeoJson, priorToGeoJson, inspectionJson,
  DEFAULT_FARM_FIELDS, DEFAULT_INSPECTION,
} from '../model/farm.js';
import { newPlanId, reasonOf } from '../model/plan.js';

/** The form's inputs: key, label, unit, step, where it lives in the plan (the gateway's field path). */
const FIELDS = [
  { key: 'lines', label: 'Lines', unit: '', step: '1', min: '1', path: 'inspection.farm.lines', integer: true },
  { key: 'spacing_m', label: 'Spacing', unit: 'm', step: '0.5', min: '0.5', path: 'inspection.farm.spacing_m' },
  { key: 'buoys_per_line', label: 'Buoys per line', unit: '', step: '1', min: '2', path: 'inspection.farm.buoys_per_line', integer: true },
  { key: 'rope_depth_m', label: 'Rope depth', unit: 'm', step: '0.1', min: '0', path: 'inspection.farm.rope_depth_m' },
  { key: 'depth_m', label: 'Run depth', unit: 'm', step: '0.1', min: '0', path: 'inspection.depth_m' },
  { key: 'speed_mps', label: 'Speed', unit: 'm/s', step: '0.1', min: '0.1', path: 'inspection.speed_mps' },
  { key: 'standoff_m', label: 'Standoff', unit: 'm', step: '0.5', min: '0.5', path: 'inspection.standoff_m' },
];
/** Preview styles by segment of the flown path. */
const SEGMENT_STYLE = {
  transit: { dashArray: '6 6', weight: 2 },
  gps_fix: { dashArray: '2 4', weight: 2 },
  survey: { weight: 2, dashArray: '10 4' },
  line: { weight: 3 },
  turn: { weight: 2, dashArray: '3 3' },
  return: { dashArray: '6 6', weight: 2 },
};

export function mountFarmEditor({ root, map, fleet, api, tools, onChange }) {
  let ends = { a: null, b: null };
  const values = { ...DEFAULT_FARM_FIELDS, ...DEFAULT_INSPECTION };
  let planId = newPlanId().replace('plan', 'inspect');
  let previewed = null;

  const placeButton = h('button', { type: 'button', class: 'tool', dataset: { testid: 'place-buoys-tool' }, 'aria-pressed': 'false' }, 'Place end buoys');
  const placeNote = h('p', { class: 'note', dataset: { testid: 'place-buoys-note' }, 'aria-live': 'polite' }, 'Place the first line\'s two end buoys on the map.');
  const nameInput = h('input', { id: 'inspection-name', type: 'text', maxlength: 64, value: planId, dataset: { testid: 'inspection-name' } });
  nameInput.addEventListener('change', () => {
    planId = nameInput.value.trim();
    onChange?.();
  });
  const form = h('div', { class: 'farm-fields' });
  const inputs = new Map();
  const errorsEl = new Map();
  for (const f of FIELDS) {
    const id = `farm-${f.key}`;
    const input = h('input', { id, type: 'number', step: f.step, min: f.min, value: String(values[f.key]), dataset: { testid: id }, 'aria-describedby': `${id}-error` });
    input.addEventListener('change', () => {
      const x = Number(input.value);
      values[f.key] = f.integer ? Math.round(x) : x;
      update();
    });
    const err = h('span', { class: 'field-error', id: `${id}-error`, dataset: { testid: `${id}-error` }, role: 'alert', hidden: true });
    inputs.set(f.key, input);
    errorsEl.set(f.path, err);
    form.append(h('label', { for: id }, `${f.label}${f.unit ? ` (${f.unit})` : ''}`), input, err);
  }
  const side = h('select', { id: 'farm-side', dataset: { testid: 'farm-side' } },
    h('option', { value: 'starboard' }, 'to starboard (right)'), h('option', { value: 'port' }, 'to port (left)'));
  side.addEventListener('change', () => {
    values.side = side.value;
    update();
  });
  form.prepend(h('label', { for: 'farm-side' }, 'Other lines lie'), side);
  const endsError = h('span', { class: 'field-error', dataset: { testid: 'farm-ends-error' }, role: 'alert', hidden: true });
  errorsEl.set('inspection.farm', endsError);
  const summary = h('p', { class: 'farm-summary', dataset: { testid: 'farm-summary' }, 'aria-live': 'polite' });
  const previewButton = h('button', { type: 'button', dataset: { testid: 'preview-button' }, onclick: () => preview() }, 'Preview path');
  const previewNote = h('p', { class: 'note', dataset: { testid: 'preview-note' }, 'aria-live': 'polite' });
  const fileInput = h('input', { id: 'farm-file', type: 'file', accept: '.geojson,.json', dataset: { testid: 'farm-file-input' } });
  fileInput.addEventListener('change', () => importFile(fileInput.files[0]));
  const saveButton = h('button', { type: 'button', dataset: { testid: 'farm-save-button' }, onclick: () => savePrior() }, 'Save farm GeoJSON');
  const fileNote = h('p', { class: 'note', dataset: { testid: 'farm-file-note' }, 'aria-live': 'polite' });
  root.append(
    h('div', { class: 'button-row' }, placeButton), placeNote, endsError,
    h('div', { class: 'field-row' }, h('label', { for: 'inspection-name' }, 'Plan name'), nameInput),
    form, summary,
    h('div', { class: 'button-row' }, previewButton), previewNote,
    h('div', { class: 'button-row files' }, saveButton, h('label', { for: 'farm-file', class: 'file-label' }, 'Import farm GeoJSON'), fileInput),
    fileNote,
  );

  // --- map ---
  const group = L.layerGroup().addTo(map);
  const geometry = L.layerGroup().addTo(group);
  const previewLayer = L.layerGroup().addTo(group);
  const endMarkers = {};
  function endMarker(which) {
    const m = L.marker([0, 0], {
      draggable: true, title: `End buoy ${which.toUpperCase()} of the first line (drag to move)`, alt: `End buoy ${which.toUpperCase()}`,
      icon: L.divIcon({ className: 'end-buoy-icon', html: `<span class="end-buoy" data-testid="end-buoy-${which}">${which.toUpperCase()}</span>`, iconSize: [22, 22], iconAnchor: [11, 11] }),
    });
    m.on('dragend', () => {
      const ll = m.getLatLng();
      ends = { ...ends, [which]: { lat: ll.lat, lon: ll.lng } };
      update();
    });
    return m;
  }
  endMarkers.a = endMarker('a');
  endMarkers.b = endMarker('b');

  tools.register('place-buoys', {
    button: placeButton,
    start() {
      ends = { a: null, b: null };
      map.getContainer().classList.add('tool-active');
      placeNote.textContent = 'Click the first line\'s start buoy (A).';
      update();
    },
    stop: () => map.getContainer().classList.remove('tool-active'),
    click(latlng) {
      const p = { lat: latlng.lat, lon: latlng.lng };
      if (!ends.a) {
        ends = { a: p, b: null };
        placeNote.textContent = 'Click the first line\'s end buoy (B).';
      } else {
        ends = { ...ends, b: p };
        placeNote.textContent = 'Both end buoys placed; drag them to adjust.';
        tools.stop();
      }
      update();
      return true;
    },
  });

  const prior = () => (ends.a && ends.b ? priorFromEndBuoys(ends.a, ends.b, values) : null);

  function draw() {
    const v = fleet.selected();
    const color = v ? vehicleColor(v.id) : '#1f5fa8';
    geometry.clearLayers();
    for (const which of ['a', 'b']) {
      if (ends[which]) endMarkers[which].setLatLng([ends[which].lat, ends[which].lon]).addTo(geometry);
    }
    const p = prior();
    if (!p) return;
    for (const line of priorGeometry(p)) {
      L.polyline([[line.start.lat, line.start.lon], [line.end.lat, line.end.lon]], { color, weight: 2, dashArray: '8 4', className: 'prior-line', interactive: false }).addTo(geometry);
      for (const b of line.buoys) L.circleMarker([b.lat, b.lon], { radius: 4, color, weight: 2, fillColor: '#fff', fillOpacity: 1, className: 'prior-buoy', interactive: false }).addTo(geometry);
    }
  }

  function update() {
    previewed = null;
    previewLayer.clearLayers();
    const p = prior();
    summary.textContent = p
      ? `Heading ${p.heading_deg.toFixed(1)}°, lines ${fmt(p.line_length_m, 1, 'm')} long, centre ${p.center_lat.toFixed(6)}, ${p.center_lon.toFixed(6)}`
      : 'No farm described yet.';
    if (p) Object.assign(summary.dataset, { headingDeg: String(p.heading_deg), lineLengthM: String(p.line_length_m), lines: String(p.lines) });
    previewButton.disabled = !p;
    draw();
    onChange?.();
  }

  async function preview() {
    const json = missionJson();
    if (!json) return;
    if (!api.offers('post', '/api/plans/preview')) {
      previewNote.textContent = 'Preview of the flown path: not available from this gateway. The farm is drawn as described; the vehicle plans its own path.';
      previewNote.dataset.state = 'unavailable';
      return;
    }
    previewNote.textContent = 'Asking the gateway for the path…';
    const res = await api.previewPlan(json, fleet.selectedId());
    if (!res.ok) {
      if (res.status === 422) showError(res.field, reasonOf(res.error, res.field));
      previewNote.textContent = `No preview: ${res.error}`;
      previewNote.dataset.state = 'error';
      return;
    }
    previewed = res.body;
    drawPreview(res.body);
    previewNote.textContent = `Preview: ${fmt(res.body.length_m, 0, 'm')}, about ${fmtDuration(res.body.estimated_duration_s)}`;
    previewNote.dataset.state = 'shown';
  }

  function drawPreview(body) {
    previewLayer.clearLayers();
    const v = fleet.selected();
    const color = v ? vehicleColor(v.id) : '#1f5fa8';
    for (const f of body.path?.features ?? []) {
      const segment = f.properties?.segment ?? 'path';
      const g = f.geometry;
      if (g?.type === 'LineString') {
        L.polyline(g.coordinates.map(([lon, lat]) => [lat, lon]), {
          color, opacity: 0.9, ...(SEGMENT_STYLE[segment] ?? { weight: 2 }), className: `preview-path preview-${segment}`,
        }).bindTooltip(f.properties?.line !== undefined ? `line ${f.properties.line}, ${f.properties.side} side` : segment.replace(/_/g, ' ')).addTo(previewLayer);
      } else if (g?.type === 'Point') {
        L.circleMarker([g.coordinates[1], g.coordinates[0]], { radius: 5, color, fillColor: '#ffd84d', fillOpacity: 1, className: 'preview-fix' })
          .bindTooltip(f.properties?.name ?? segment).addTo(previewLayer);
      }
    }
  }

  async function importFile(file) {
    if (!file) return;
    try {
      const { prior: p, notes } = priorFromGeoJson(JSON.parse(await readFileText(file)), { rope_depth_m: values.rope_depth_m });
      setPrior(p);
      fileNote.textContent = `Imported ${p.lines} lines from ${file.name}${notes.length ? `: ${notes.join('; ')}` : ''}`;
      const lines = priorGeometry(p);
      map.fitBounds(lines.flatMap((l) => [[l.start.lat, l.start.lon], [l.end.lat, l.end.lon]]), { maxZoom: 19, padding: [40, 40] });
    } catch (err) {
      fileNote.textContent = `Could not import ${file.name}: ${err.message}`;
    }
    fileInput.value = '';
  }

  function setPrior(p) {
    Object.assign(values, { lines: p.lines, spacing_m: p.spacing_m, buoys_per_line: p.buoys_per_line, rope_depth_m: p.rope_depth_m });
    for (const key of ['lines', 'spacing_m', 'buoys_per_line', 'rope_depth_m']) inputs.get(key).value = String(values[key]);
    ends = endBuoysOfPrior(p, values.side);
    update();
  }

  function savePrior() {
    const p = prior();
    if (p) download(`${planId || 'farm'}-farm.geojson`, JSON.stringify(priorToGeoJson(p), null, 2));
  }

  function clearErrors() {
    for (const el of errorsEl.values()) {
      el.textContent = '';
      el.hidden = true;
    }
    for (const input of inputs.values()) input.removeAttribute('aria-invalid');
  }

  function showError(field, message) {
    clearErrors();
    const key = [...errorsEl.keys()].find((k) => field === k) ?? (field?.startsWith('inspection.farm') ? 'inspection.farm' : null);
    const el = key ? errorsEl.get(key) : endsError;
    el.textContent = key === 'inspection.farm' && field !== key ? `${field}: ${message}` : message;
    el.hidden = false;
    const f = FIELDS.find((x) => x.path === key);
    if (f) inputs.get(f.key).setAttribute('aria-invalid', 'true');
  }

  function missionJson() {
    clearErrors();
    const p = prior();
    if (!p) {
      showError('inspection.farm', 'place the first line\'s two end buoys first');
      return null;
    }
    return inspectionJson(planId, p, { depth_m: values.depth_m, speed_mps: values.speed_mps, standoff_m: values.standoff_m });
  }

  fleet.on('select', draw);
  update();

  return {
    missionJson,
    /** The inspection's JSON as it stands (null before the end buoys are placed). */
    draftJson() {
      const p = prior();
      return p ? inspectionJson(planId, p, { depth_m: values.depth_m, speed_mps: values.speed_mps, standoff_m: values.standoff_m }) : null;
    },
    showError,
    clearErrors,
    /** Describe the farm of an inspection plan (e.g. the vehicle's). */
    load(json) {
      planId = json.plan_id;
      nameInput.value = planId;
      Object.assign(values, { depth_m: json.inspection.depth_m, speed_mps: json.inspection.speed_mps, standoff_m: json.inspection.standoff_m });
      for (const key of ['depth_m', 'speed_mps', 'standoff_m']) inputs.get(key).value = String(values[key]);
      setPrior(json.inspection.farm);
    },
    previewed: () => previewed,
    setVisible(visible) {
      if (visible) group.addTo(map);
      else group.remove();
    },
  };
}
