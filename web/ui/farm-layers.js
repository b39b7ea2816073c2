// The farm as each vehicle mapped it, in the vehicle's colour, each layer toggled: buoys with their
// 2-sigma ellipses, lines with their lateral uncertainty, the current rope fit, raw detections, the
// prior beside the estimate (an arrow from each prior buoy to its estimate) and an earlier visit.
import { L } from '../leaflet.js';
import { h, fmtClock } from '../dom.js';
import { vehicleColor } from '../colors.js';
import { covarianceEllipse, ellipseRing, lineBand, matchPriorBuoys, SIGMAS } from '../model/farm-map.js';
import { priorGeometry } from '../model/farm.js';
import { bearingDeg } from '../model/geo.js';

/** Raw detections kept per vehicle. */
const DETECTIONS_KEPT = 3000;

const LAYERS = [
  { key: 'buoys', label: `Buoys (${SIGMAS}σ ellipses)`, on: true },
  { key: 'lines', label: 'Lines (lateral uncertainty)', on: true },
  { key: 'rope', label: 'Current rope fit', on: true },
  { key: 'detections', label: 'Raw detections', on: false },
  { key: 'prior', label: 'Prior and where its buoys went', on: true },
  { key: 'visit', label: 'Earlier visit', on: false },
];

const ll = (p) => [p.lat, p.lon];

export function mountFarmLayers({ root, map, fleet, api }) {
  const groups = Object.fromEntries(LAYERS.map((l) => [l.key, L.layerGroup()]));
  const perVehicle = new Map(); // id -> {layers per key, priors, lastSeen}
  const notes = h('ul', { class: 'notes', dataset: { testid: 'farm-layers-notes' } });
  const list = h('div', { class: 'layer-toggles', role: 'group', 'aria-label': 'Farm layers' });
  for (const l of LAYERS) {
    const box = h('input', { type: 'checkbox', id: `layer-${l.key}`, checked: l.on, dataset: { testid: `layer-${l.key}` } });
    box.addEventListener('change', () => (box.checked ? groups[l.key].addTo(map) : groups[l.key].remove()));
    if (l.on) groups[l.key].addTo(map);
    list.append(h('label', { for: `layer-${l.key}` }, box, ` ${l.label}`));
  }
  const counts = h('p', { class: 'note', dataset: { testid: 'farm-counts' }, 'aria-live': 'off' });
  root.append(list, counts, notes);

  function entry(id) {
    if (!perVehicle.has(id)) {
      const layers = Object.fromEntries(LAYERS.map((l) => [l.key, L.layerGroup().addTo(groups[l.key])]));
      perVehicle.set(id, { layers, prior: null, priorHash: null, lastSeen: new Map(), counts: new Map(), detections: [], map: null });
    }
    return perVehicle.get(id);
  }

  function buoyTip(id, b, e) {
    const seen = Number.isFinite(b.last_seen_unix_s) ? b.last_seen_unix_s : e.lastSeen.get(b.id);
    const el = covarianceEllipse(b.cov_ne_m2);
    return `${id} buoy ${b.id}: ${b.count} detections, last seen ${fmtClock(seen)}; ${SIGMAS}σ ${el.major_m.toFixed(2)} × ${el.minor_m.toFixed(2)} m`;
  }

  function drawMap(m) {
    const e = entry(m.vehicle_id);
    e.map = m;
    const color = vehicleColor(m.vehicle_id);
    const now = Date.now() / 1000;
    for (const b of m.buoys) {
      if ((e.counts.get(b.id) ?? -1) < b.count) e.lastSeen.set(b.id, now);
      e.counts.set(b.id, b.count);
    }
    const { buoys, lines, rope } = e.layers;
    buoys.clearLayers();
    lines.clearLayers();
    rope.clearLayers();
    for (const b of m.buoys) {
      const ring = ellipseRing(b, covarianceEllipse(b.cov_ne_m2));
      L.polygon(ring.map(ll), { color, weight: 1, fillOpacity: 0.25, className: 'farm-buoy-ellipse', interactive: false }).addTo(buoys);
      L.circleMarker(ll(b), { radius: 3, color: '#111', weight: 1, fillColor: color, fillOpacity: 1, className: 'farm-buoy' })
        .bindTooltip(buoyTip(m.vehicle_id, b, e)).addTo(buoys);
    }
    for (const line of m.lines) {
      L.polygon(lineBand(line).map(ll), { color, weight: 0, fillOpacity: 0.2, className: 'farm-line-band', interactive: false }).addTo(lines);
      L.polyline([ll(line.start), ll(line.end)], { color, weight: 2, className: 'farm-line' })
        .bindTooltip(`${m.vehicle_id} line ${line.id}: heading ${line.heading_deg.toFixed(1)}°, ±${line.lateral_std_m.toFixed(2)} m (1σ)`).addTo(lines);
    }
    if (m.rope_fit) {
      L.polyline([ll(m.rope_fit.start), ll(m.rope_fit.end)], { color: '#111', weight: 2, dashArray: '2 4', className: 'farm-rope-fit' })
        .bindTooltip(`${m.vehicle_id} rope fit: ${m.rope_fit.detections} detections, ${(m.rope_fit.inlier_ratio * 100).toFixed(0)} % inliers`).addTo(rope);
    }
    drawPrior(m.vehicle_id);
    renderCounts();
  }

  function drawPrior(id) {
    const e = entry(id);
    const layer = e.layers.prior;
    layer.clearLayers();
    if (!e.prior) return;
    const color = vehicleColor(id);
    const priorLines = priorGeometry(e.prior);
    const priorBuoys = priorLines.flatMap((l) => l.buoys);
    for (const line of priorLines) {
      L.polyline([ll(line.start), ll(line.end)], { color: '#555', weight: 1.5, dashArray: '6 4', className: 'farm-prior-line', interactive: false }).addTo(layer);
    }
    for (const b of priorBuoys) L.circleMarker(ll(b), { radius: 4, color: '#555', weight: 1.5, fill: false, className: 'farm-prior-buoy', interactive: false }).addTo(layer);
    for (const pair of matchPriorBuoys(priorBuoys, e.map?.buoys ?? [])) {
      if (pair.distance_m < 0.2) continue;
      L.polyline([ll(pair.prior), ll(pair.estimate)], { color, weight: 1.5, className: 'farm-prior-arrow', interactive: false }).addTo(layer);
      const angle = bearingDeg(pair.prior, pair.estimate);
      L.marker(ll(pair.estimate), {
        interactive: false, keyboard: false,
        icon: L.divIcon({ className: 'arrow-head-icon', html: `<span class="arrow-head" style="transform: rotate(${angle}deg); border-bottom-color:${color}"></span>`, iconSize: [0, 0] }),
      }).addTo(layer);
    }
  }

  /** The prior of the vehicle's running inspection, from its stored plan revisions. */
  async function refreshPrior(v) {
    const e = entry(v.id);
    const hash = v.mission?.hash ?? null;
    if (hash === e.priorHash) return;
    e.priorHash = hash;
    if (!hash) return;
    const res = await api.missions(v.id);
    const record = res.ok ? [...res.body].reverse().find((r) => r.hash === hash) : null;
    e.prior = record?.plan?.inspection?.farm ?? null;
    drawPrior(v.id);
    if (isVisitShown()) refreshVisit(v.id);
  }

  const isVisitShown = () => api.offers('get', '/api/vehicles/{id}/farm/visits');

  async function refreshVisit(id) {
    const e = entry(id);
    const layer = e.layers.visit;
    const res = await api.farmVisits(id);
    layer.clearLayers();
    if (!res.ok || !Array.isArray(res.body)) return;
    const current = fleet.vehicle(id)?.mission?.revision;
    const earlier = res.body.filter((visit) => visit.revision !== current).pop();
    if (!earlier?.map) return;
    for (const b of earlier.map.buoys ?? []) L.circleMarker(ll(b), { radius: 3, color: '#444', weight: 1, fillColor: '#bbb', fillOpacity: 1, className: 'farm-visit-buoy' }).bindTooltip(`${id} earlier visit (${earlier.plan_id ?? 'plan'} rev ${earlier.revision}): buoy ${b.id}`).addTo(layer);
    for (const line of earlier.map.lines ?? []) L.polyline([ll(line.start), ll(line.end)], { color: '#444', weight: 1.5, dashArray: '1 3', className: 'farm-visit-line', interactive: false }).addTo(layer);
  }

  function addDetections(msg) {
    const e = entry(msg.vehicle_id);
    const color = vehicleColor(msg.vehicle_id);
    for (const d of msg.detections ?? []) {
      const marker = L.circleMarker(ll(d), { radius: 1.5, color: d.kind === 'buoy' ? '#111' : color, weight: 1, fillOpacity: 0.6, className: `farm-detection farm-detection-${d.kind}`, interactive: false });
      marker.addTo(e.layers.detections);
      e.detections.push(marker);
      if (e.detections.length > DETECTIONS_KEPT) e.layers.detections.removeLayer(e.detections.shift());
    }
    renderCounts();
  }

  function renderCounts() {
    const parts = [...perVehicle.entries()].filter(([, e]) => e.map).map(([id, e]) => `${id}: ${e.map.buoys.length} buoys, ${e.map.lines.length} lines`);
    counts.textContent = parts.length ? parts.join(' · ') : 'No farm mapped yet.';
  }

  function renderNotes() {
    const missing = [];
    if (!api.offers('get', '/api/vehicles/{id}/detections')) missing.push('Raw detections: not available from this gateway');
    if (!isVisitShown()) missing.push('Earlier visits: not available from this gateway');
    notes.replaceChildren(...missing.map((text) => h('li', {}, text)));
  }

  fleet.on('map', drawMap);
  fleet.on('detections', addDetections);
  fleet.on('vehicle', (v) => {
    if (v.mission?.hash !== entry(v.id).priorHash) refreshPrior(v);
  });
  return {
    /** Fetch each vehicle's map once (the live stream sends only changes). */
    async start() {
      renderNotes();
      renderCounts();
      for (const v of fleet.vehicles()) {
        if (isVisitShown()) refreshVisit(v.id);
        if (api.offers('get', '/api/vehicles/{id}/detections')) {
          const res = await api.detections(v.id);
          if (res.ok && Array.isArray(res.body)) addDetections({ vehicle_id: v.id, detections: res.body });
        }
        const res = await api.farm(v.id);
        if (res.ok && (res.body?.buoys?.length || res.body?.lines?.length)) drawMap(res.body);
      }
    },
  };
}
