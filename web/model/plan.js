// The waypoint plan: plain objects and pure functions over them (edit, check, measure, convert to
// the gateway's JSON). Never touches the DOM or the network; every function returns a new plan.
import { distanceM } from './geo.js';
import { SAM, powerW, HOLD_SPEED_MPS } from './vehicle.js';

/** Defaults for a new waypoint. */
export const DEFAULT_WAYPOINT = Object.freeze({ depth_m: 2, speed_mps: 1, sensors: Object.freeze(['sidescan']) });
/** Default station-keeping hold when the operator ticks "hold". */
export const DEFAULT_HOLD = Object.freeze({ duration_s: 30, radius_m: 10 });

/** A new, empty plan. */
export function emptyPlan(plan_id = newPlanId()) {
  return { plan_id, waypoints: [] };
}

/** A plan id from the time of day, e.g. `plan-0915-42`. */
export function newPlanId(now = new Date()) {
  const pad = (n) => String(n).padStart(2, '0');
  return `plan-${pad(now.getHours())}${pad(now.getMinutes())}-${pad(now.getSeconds())}`;
}

/** A waypoint at a position with the defaults (or those of `like`, e.g. its neighbour). */
export function makeWaypoint(lat, lon, like = DEFAULT_WAYPOINT) {
  return {
    lat,
    lon,
    depth_m: like.depth_m,
    speed_mps: like.speed_mps,
    sensors: [...(like.sensors ?? [])],
    hold: null,
  };
}

function withWaypoints(plan, waypoints) {
  return { ...plan, waypoints };
}

/** The plan with a waypoint appended. */
export function appendWaypoint(plan, lat, lon) {
  const last = plan.waypoints[plan.waypoints.length - 1];
  return withWaypoints(plan, [...plan.waypoints, makeWaypoint(lat, lon, last ?? DEFAULT_WAYPOINT)]);
}

/** The plan with a waypoint inserted at `index` (before the one now there), like its predecessor. */
export function insertWaypoint(plan, index, lat, lon) {
  const i = Math.max(0, Math.min(index, plan.waypoints.length));
  const like = plan.waypoints[i - 1] ?? plan.waypoints[i] ?? DEFAULT_WAYPOINT;
  const waypoints = [...plan.waypoints];
  waypoints.splice(i, 0, makeWaypoint(lat, lon, like));
  return withWaypoints(plan, waypoints);
}

/** The plan with waypoint `index` moved to a new position. */
export function moveWaypoint(plan, index, lat, lon) {
  return updateWaypoint(plan, index, { lat, lon });
}

/** The plan with some fields of waypoint `index` replaced. */
export function updateWaypoint(plan, index, fields) {
  if (!plan.waypoints[index]) return plan;
  return withWaypoints(plan, plan.waypoints.map((w, i) => (i === index ? { ...w, ...fields } : w)));
}

/** The plan without waypoint `index`. */
export function removeWaypoint(plan, index) {
  if (!plan.waypoints[index]) return plan;
  return withWaypoints(plan, plan.waypoints.filter((_, i) => i !== index));
}

/** The plan with waypoint `from` moved to position `to` in the order. */
export function reorderWaypoint(plan, from, to) {
  const n = plan.waypoints.length;
  if (from < 0 || from >= n || to < 0 || to >= n || from === to) return plan;
  const waypoints = [...plan.waypoints];
  const [w] = waypoints.splice(from, 1);
  waypoints.splice(to, 0, w);
  return withWaypoints(plan, waypoints);
}

/**
 * Obvious mistakes the page can see before asking the gateway (which checks the vehicle's limits):
 * `[{field, message}]` with the gateway's field paths, empty when none.
 */
export function checkPlan(plan) {
  const problems = [];
  const bad = (field, message) => problems.push({ field, message });
  if (!String(plan.plan_id ?? '').trim()) bad('plan_id', 'the plan needs a name');
  if (plan.waypoints.length === 0) bad('waypoints', 'the plan has no waypoints: click the map to add some');
  plan.waypoints.forEach((w, i) => {
    const at = `waypoints[${i}]`;
    if (!(Number.isFinite(w.lat) && Math.abs(w.lat) <= 90)) bad(`${at}.lat`, 'not a latitude');
    if (!(Number.isFinite(w.lon) && Math.abs(w.lon) <= 180)) bad(`${at}.lon`, 'not a longitude');
    if (!Number.isFinite(w.depth_m)) bad(`${at}.depth_m`, 'not a number');
    else if (w.depth_m < 0) bad(`${at}.depth_m`, 'a depth is 0 or more metres below the surface');
    if (!Number.isFinite(w.speed_mps)) bad(`${at}.speed_mps`, 'not a number');
    else if (w.speed_mps <= 0) bad(`${at}.speed_mps`, 'a speed is more than 0 m/s');
    if (w.hold) {
      if (!(Number.isFinite(w.hold.radius_m) && w.hold.radius_m > 0)) bad(`${at}.hold.radius_m`, 'a radius is more than 0 m');
      if (w.hold.duration_s !== null && w.hold.duration_s !== undefined
        && !(Number.isFinite(w.hold.duration_s) && w.hold.duration_s > 0)) {
        bad(`${at}.hold.duration_s`, 'a duration is more than 0 s (leave it empty to hold until stopped)');
      }
    }
  });
  return problems;
}

/** Length of each leg between waypoints, m (leg i ends at waypoint i + 1). */
export function legLengthsM(plan) {
  const out = [];
  for (let i = 1; i < plan.waypoints.length; i += 1) out.push(distanceM(plan.waypoints[i - 1], plan.waypoints[i]));
  return out;
}

/**
 * What flying the plan takes: length, duration and energy, from `start` ({lat, lon}, the vehicle;
 * optional) through every waypoint, holds included. `model` is the vehicle (SAM by default);
 * `batteryFraction` what it has now.
 */
export function planBudget(plan, { start = null, model = SAM, batteryFraction = null } = {}) {
  let length_m = 0;
  let transit_m = 0;
  let duration_s = 0;
  let energy_wh = 0;
  let holdsUntilStopped = 0;
  plan.waypoints.forEach((w, i) => {
    const from = i === 0 ? start : plan.waypoints[i - 1];
    if (from && w.speed_mps > 0) {
      const d = distanceM(from, w);
      if (i === 0) transit_m = d;
      else length_m += d;
      const t = d / w.speed_mps;
      duration_s += t;
      energy_wh += (powerW(model, w.speed_mps, w.sensors) * t) / 3600;
    }
    if (w.hold) {
      if (Number.isFinite(w.hold.duration_s) && w.hold.duration_s > 0) {
        duration_s += w.hold.duration_s;
        energy_wh += (powerW(model, HOLD_SPEED_MPS, w.sensors) * w.hold.duration_s) / 3600;
      } else {
        holdsUntilStopped += 1;
      }
    }
  });
  const battery_used_fraction = energy_wh / model.battery_capacity_wh;
  const battery_left_fraction = Number.isFinite(batteryFraction) ? batteryFraction - battery_used_fraction : null;
  return { length_m, transit_m, duration_s, energy_wh, battery_used_fraction, battery_left_fraction, holdsUntilStopped };
}

/** The plan as `PUT /api/vehicles/{id}/mission` takes it. */
export function toMissionJson(plan) {
  return {
    plan_id: plan.plan_id,
    waypoints: plan.waypoints.map((w) => {
      const out = { lat: w.lat, lon: w.lon, depth_m: w.depth_m, speed_mps: w.speed_mps, sensors: [...w.sensors] };
      if (w.hold) {
        out.hold = {};
        if (Number.isFinite(w.hold.duration_s)) out.hold.duration_s = w.hold.duration_s;
        out.hold.radius_m = w.hold.radius_m;
      }
      return out;
    }),
  };
}

/** A waypoint plan from the gateway's JSON (a stored mission revision); null when it is not one. */
export function fromMissionJson(json) {
  if (!json || !Array.isArray(json.waypoints)) return null;
  return {
    plan_id: String(json.plan_id ?? ''),
    waypoints: json.waypoints.map((w) => ({
      lat: Number(w.lat),
      lon: Number(w.lon),
      depth_m: Number(w.depth_m),
      speed_mps: Number(w.speed_mps),
      sensors: Array.isArray(w.sensors) ? w.sensors.map(String) : [],
      hold: w.hold ? { duration_s: Number.isFinite(w.hold.duration_s) ? w.hold.duration_s : null, radius_m: Number(w.hold.radius_m) } : null,
    })),
  };
}

/**
 * A field path of the gateway's 422 (`waypoints[2].depth_m`, `waypoints[0].hold.radius_m`,
 * `inspection.farm.spacing_m`) as {index, field}; index is null outside the waypoint list.
 */
export function parseFieldPath(path) {
  const m = /^waypoints\[(\d+)\](?:\.(.+))?$/.exec(path ?? '');
  if (m) return { index: Number(m[1]), field: m[2] ?? null };
  return { index: null, field: path ?? null };
}

/** The reason of a gateway error without its leading `field: `. */
export function reasonOf(error, field) {
  const text = String(error ?? '');
  return field && text.startsWith(`${field}: `) ? text.slice(field.length + 2) : text;
}
