// The fleet on the map: each vehicle a marker with its heading in its own colour, its track and a
// circle of its position uncertainty. Clicking a marker selects the vehicle. Draws only.
import { L } from '../leaflet.js';
import { vehicleColor } from '../colors.js';

/** Positions less certain than this are not track, m (the gateway's TRACK_MAX_STD_M). */
const TRACK_MAX_STD_M = 20;
/** Track points kept on the page per vehicle. */
const TRACK_POINTS = 2000;

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}

function iconHtml(v, selected) {
  const heading = Number.isFinite(v.heading_deg) ? v.heading_deg : 0;
  const color = vehicleColor(v.id);
  const cls = ['vehicle', v.online ? '' : 'offline', selected ? 'selected' : ''].join(' ');
  return `<div class="${cls}" data-vehicle-id="${escapeHtml(v.id)}" data-testid="vehicle-marker-${escapeHtml(v.id)}"
    data-lat="${v.lat}" data-lon="${v.lon}" data-heading-deg="${heading.toFixed(1)}" data-mode="${escapeHtml(v.mode ?? '')}"
    data-std-m="${Number.isFinite(v.position_std_m) ? v.position_std_m.toFixed(2) : ''}">
    <div class="arrow" style="transform: rotate(${heading}deg)"><svg viewBox="0 0 28 28" aria-hidden="true">
      <path d="M14 2 L23 25 L14 19 L5 25 Z" fill="${color}" stroke="#111" stroke-width="1.2"/></svg></div>
    <span class="label" style="border-color:${color}">${escapeHtml(v.id)}</span></div>`;
}

export function createFleetLayer({ map, fleet }) {
  const entries = new Map(); // id -> {marker, track, circle}
  let centred = false;
  let guessed = false;

  function icon(v) {
    return L.divIcon({ className: 'vehicle-icon', html: iconHtml(v, fleet.selectedId() === v.id), iconSize: [28, 28], iconAnchor: [14, 14] });
  }

  function draw(v) {
    if (!Number.isFinite(v.lat) || !Number.isFinite(v.lon)) return;
    const color = vehicleColor(v.id);
    let e = entries.get(v.id);
    if (!e) {
      const marker = L.marker([v.lat, v.lon], { icon: icon(v), title: `${v.id} (select)`, alt: v.id, keyboard: true, riseOnHover: true }).addTo(map);
      marker.on('click', () => fleet.select(v.id));
      const track = L.polyline(fleet.track(v.id), { color, weight: 2, opacity: 0.75, interactive: false, className: 'vehicle-track' }).addTo(map);
      const circle = L.circle([v.lat, v.lon], { radius: 1, color, weight: 1, fillOpacity: 0.08, interactive: false, className: 'vehicle-uncertainty' }).addTo(map);
      e = { marker, track, circle };
      entries.set(v.id, e);
    } else {
      e.marker.setLatLng([v.lat, v.lon]);
      e.marker.setIcon(icon(v));
      e.circle.setLatLng([v.lat, v.lon]);
    }
    if (Number.isFinite(v.position_std_m)) e.circle.setRadius(v.position_std_m);
    const points = e.track.getLatLngs();
    const last = points[points.length - 1];
    const known = Number.isFinite(v.position_std_m) && v.position_std_m <= TRACK_MAX_STD_M;
    if (known && (!last || map.distance(last, [v.lat, v.lon]) > 0.5)) {
      e.track.addLatLng([v.lat, v.lon]);
      if (points.length > TRACK_POINTS) e.track.setLatLngs(points.slice(-TRACK_POINTS * 0.75));
    }
    // Centre on the first vehicle once its position is known (before its first fix it believes
    // itself at the farm origin); until then on wherever it believes it is.
    if (!centred) {
      if (known || !guessed) map.setView([v.lat, v.lon], 18);
      guessed = true;
      centred = known;
    }
  }

  fleet.on('vehicle', draw);
  fleet.on('tracks', (tracks) => {
    for (const [id, points] of tracks) entries.get(id)?.track.setLatLngs(points);
  });
  fleet.on('select', () => fleet.vehicles().forEach((v) => entries.get(v.id)?.marker.setIcon(icon(v))));
  return {};
}
