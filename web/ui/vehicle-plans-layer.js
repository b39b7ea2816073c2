// The plan each vehicle has on board, drawn in its colour (a dotted line through its waypoints),
// so the operator sees what every vehicle will fly, not only the plan being edited. Draws only.
import { L } from '../leaflet.js';
import { vehicleColor } from '../colors.js';

export function createVehiclePlansLayer({ map, fleet, api }) {
  const group = L.layerGroup().addTo(map);
  const drawn = new Map(); // id -> {hash, layer}

  async function refresh(v) {
    const hash = v.mission?.hash ?? null;
    const current = drawn.get(v.id);
    if (current?.hash === hash) return;
    current?.layer.remove();
    const layer = L.layerGroup().addTo(group);
    drawn.set(v.id, { hash, layer });
    if (!hash) return;
    const res = await api.missions(v.id);
    if (drawn.get(v.id)?.layer !== layer || !res.ok || !Array.isArray(res.body)) return;
    const plan = [...res.body].reverse().find((r) => r.hash === hash)?.plan;
    if (!Array.isArray(plan?.waypoints)) return;
    const color = vehicleColor(v.id);
    const points = plan.waypoints.map((w) => [w.lat, w.lon]);
    L.polyline(points, { color, weight: 2, opacity: 0.8, dashArray: '1 6', lineCap: 'round', className: 'vehicle-plan', interactive: false }).addTo(layer);
    for (const p of points) L.circleMarker(p, { radius: 3, color, weight: 1, fillOpacity: 0.6, className: 'vehicle-plan-waypoint', interactive: false }).addTo(layer);
  }

  fleet.on('vehicle', refresh);
  return {};
}
