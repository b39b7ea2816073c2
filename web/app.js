// Kelpie's browser map: every vehicle as a marker with its id and heading, and its track, live.
// Works offline: the base layer is a metric grid drawn in the browser; map tiles are used only when
// the page is opened with ?tiles=<URL template> (e.g. a local tile server).
import * as L from '/vendor/leaflet/leaflet-src.esm.js';
import { createGridLayer } from './grid.js';
import { connectFleet } from './fleet-stream.js';

const params = new URLSearchParams(window.location.search);
const map = L.map('map', { zoomControl: true, maxZoom: 22 }).setView([58.2497, 11.4462], 17);
createGridLayer(L).addTo(map);
L.control.scale({ metric: true, imperial: false }).addTo(map);
if (params.get('tiles')) {
  L.tileLayer(params.get('tiles'), { maxZoom: 22, maxNativeZoom: 19, opacity: 0.8 }).addTo(map);
}

const vehicles = new Map(); // id -> { marker, track, data }
// Positions less certain than this are not drawn as track, m (the gateway's TRACK_MAX_STD_M).
const TRACK_MAX_STD_M = 20;
let fitted = false;

const ARROW_SVG =
  '<svg viewBox="0 0 28 28"><path d="M14 2 L23 25 L14 19 L5 25 Z" fill="#d2461e" stroke="#222" stroke-width="1.2"/></svg>';

function iconHtml(v) {
  const heading = Number.isFinite(v.heading_deg) ? v.heading_deg : 0;
  const cls = v.online ? 'vehicle' : 'vehicle offline';
  return `<div class="${cls}" data-vehicle-id="${escapeHtml(v.id)}" data-lat="${v.lat}" data-lon="${v.lon}"
    data-heading-deg="${heading.toFixed(1)}" data-mode="${escapeHtml(v.mode ?? '')}">
    <div class="arrow" style="transform: rotate(${heading}deg)">${ARROW_SVG}</div>
    <span class="label">${escapeHtml(v.id)}</span></div>`;
}

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}

function upsertVehicle(v) {
  if (!Number.isFinite(v.lat) || !Number.isFinite(v.lon)) {
    renderList(v);
    return;
  }
  let entry = vehicles.get(v.id);
  const icon = L.divIcon({ className: 'vehicle-icon', html: iconHtml(v), iconSize: [28, 28], iconAnchor: [14, 14] });
  if (!entry) {
    const marker = L.marker([v.lat, v.lon], { icon, title: v.id }).addTo(map);
    const track = L.polyline([], { color: '#1f5fa8', weight: 2, opacity: 0.7 }).addTo(map);
    entry = { marker, track, data: v };
    vehicles.set(v.id, entry);
  } else {
    entry.marker.setLatLng([v.lat, v.lon]);
    entry.marker.setIcon(icon);
  }
  const points = entry.track.getLatLngs();
  const last = points[points.length - 1];
  // Before its first fix a vehicle's estimate is a guess (sigma about 100 m): not track.
  const known = Number.isFinite(v.position_std_m) && v.position_std_m <= TRACK_MAX_STD_M;
  if (known && (!last || map.distance(last, [v.lat, v.lon]) > 0.5)) {
    entry.track.addLatLng([v.lat, v.lon]);
    if (points.length > 2000) entry.track.setLatLngs(points.slice(-1500));
  }
  entry.data = v;
  renderList(v);
  if (!fitted) {
    fitted = true;
    map.setView([v.lat, v.lon], 18);
  }
}

function renderList(v) {
  const list = document.getElementById('vehicle-list');
  let item = list.querySelector(`li[data-id="${CSS.escape(v.id)}"]`);
  if (!item) {
    item = document.createElement('li');
    item.dataset.id = v.id;
    list.appendChild(item);
  }
  item.className = v.online ? 'online' : 'offline';
  const depth = Number.isFinite(v.depth_m) ? `${v.depth_m.toFixed(1)} m` : '–';
  const heading = Number.isFinite(v.heading_deg) ? `${v.heading_deg.toFixed(0)}°` : '–';
  item.innerHTML = `<span class="id">${escapeHtml(v.id)}</span> · ${v.online ? escapeHtml(v.mode) : 'offline'}<br>
    depth ${depth} · heading ${heading}`;
}

function addEvent(e) {
  const list = document.getElementById('event-list');
  const item = document.createElement('li');
  item.textContent = `${e.vehicle_id}: ${e.text}`;
  item.dataset.severity = e.severity;
  list.prepend(item);
  while (list.children.length > 100) list.lastChild.remove();
}

function applyTracks(tracks) {
  for (const [id, points] of Object.entries(tracks ?? {})) {
    const entry = vehicles.get(id);
    if (entry) entry.track.setLatLngs(points);
  }
}

connectFleet({
  onStatus(state) {
    const el = document.getElementById('link-status');
    el.dataset.state = state;
    el.textContent = state === 'open' ? 'live' : state === 'closed' ? 'disconnected, retrying…' : 'connecting…';
  },
  onMessage(msg) {
    if (msg.type === 'snapshot') {
      msg.vehicles.forEach(upsertVehicle);
      applyTracks(msg.tracks);
    } else if (msg.type === 'vehicle') {
      upsertVehicle(msg.vehicle);
    } else if (msg.type === 'event') {
      addEvent(msg.event);
    }
  },
});

window.kelpie = { map, vehicles };
