// Plans as files: the page's GeoJSON (a LineString of the path and a Point per waypoint with its
// depth, speed, sensors and hold), and the waypoints of a QGroundControl `.plan`. Pure; text in, plan out.
import { makeWaypoint, DEFAULT_WAYPOINT } from './plan.js';

/** GeoJSON `kind` of the features the page writes. */
const PATH_KIND = 'plan_path';
const WAYPOINT_KIND = 'waypoint';

/** The plan as a GeoJSON FeatureCollection. */
export function planToGeoJson(plan) {
  const coords = plan.waypoints.map((w) => [w.lon, w.lat]);
  const points = plan.waypoints.map((w, index) => ({
    type: 'Feature',
    geometry: { type: 'Point', coordinates: [w.lon, w.lat] },
    properties: { kind: WAYPOINT_KIND, index, depth_m: w.depth_m, speed_mps: w.speed_mps, sensors: w.sensors, hold: w.hold },
  }));
  const path = { type: 'Feature', geometry: { type: 'LineString', coordinates: coords }, properties: { kind: PATH_KIND, plan_id: plan.plan_id } };
  return { type: 'FeatureCollection', properties: { plan_id: plan.plan_id }, features: [path, ...points] };
}

function finite(x, fallback) {
  return Number.isFinite(x) ? x : fallback;
}

function waypointFrom(coords, props, like) {
  const w = makeWaypoint(coords[1], coords[0], like);
  if (props) {
    w.depth_m = finite(props.depth_m, w.depth_m);
    w.speed_mps = finite(props.speed_mps, w.speed_mps);
    if (Array.isArray(props.sensors)) w.sensors = props.sensors.map(String);
    if (props.hold && Number.isFinite(props.hold.radius_m)) {
      w.hold = { duration_s: Number.isFinite(props.hold.duration_s) ? props.hold.duration_s : null, radius_m: props.hold.radius_m };
    }
  }
  return w;
}

/**
 * A plan from GeoJSON: the page's own files, else the Points in order, else the first LineString's
 * vertices (with `defaults`). Returns `{plan, notes}` or throws an Error saying what is wrong.
 */
export function planFromGeoJson(json, { defaults = DEFAULT_WAYPOINT, plan_id = 'imported' } = {}) {
  const features = json?.type === 'FeatureCollection' ? json.features : json?.type === 'Feature' ? [json] : null;
  if (!Array.isArray(features)) throw new Error('not a GeoJSON Feature or FeatureCollection');
  const points = features.filter((f) => f?.geometry?.type === 'Point');
  const line = features.find((f) => f?.geometry?.type === 'LineString');
  const notes = [];
  let waypoints;
  if (points.length) {
    const sorted = [...points].sort((a, b) => finite(a.properties?.index, 0) - finite(b.properties?.index, 0));
    waypoints = sorted.map((f) => waypointFrom(f.geometry.coordinates, f.properties, defaults));
  } else if (line) {
    waypoints = line.geometry.coordinates.map((c) => waypointFrom(c, null, defaults));
    notes.push(`depth ${defaults.depth_m} m and speed ${defaults.speed_mps} m/s given to every waypoint`);
  } else {
    throw new Error('no Point or LineString to make waypoints from');
  }
  if (waypoints.some((w) => !Number.isFinite(w.lat) || !Number.isFinite(w.lon))) throw new Error('a coordinate is not a number');
  const id = json.properties?.plan_id ?? line?.properties?.plan_id ?? plan_id;
  return { plan: { plan_id: String(id), waypoints }, notes };
}

/** MAVLink commands read from a QGroundControl plan. */
const MAV_CMD = { WAYPOINT: 16, LOITER_UNLIM: 17, LOITER_TURNS: 18, LOITER_TIME: 19, SPLINE_WAYPOINT: 82, DO_CHANGE_SPEED: 178 };

function simpleItems(items, notes) {
  const out = [];
  for (const item of items ?? []) {
    if (item?.type === 'SimpleItem') out.push(item);
    else if (item?.type === 'ComplexItem' && Array.isArray(item.TransectStyleComplexItem?.Items)) {
      out.push(...simpleItems(item.TransectStyleComplexItem.Items, notes));
    } else if (item?.type === 'ComplexItem') {
      notes.push(`a ${item.complexItemType ?? 'complex'} item without waypoints was left out`);
    }
  }
  return out;
}

/**
 * The waypoints of a QGroundControl `.plan` (JSON text or object): navigation waypoints and loiters
 * (a timed loiter becomes a station-keeping hold), speed changes applied to what follows, a
 * negative altitude read as depth. Returns `{plan, notes}` or throws an Error saying what is wrong.
 */
export function planFromQgc(input, { defaults = DEFAULT_WAYPOINT, minHoldRadiusM = 5, plan_id = 'qgc-plan' } = {}) {
  const json = typeof input === 'string' ? JSON.parse(input) : input;
  if (json?.fileType !== 'Plan' || !json.mission) throw new Error('not a QGroundControl plan (fileType "Plan" with a mission)');
  const notes = [];
  let speed = finite(json.mission.cruiseSpeed, defaults.speed_mps);
  const waypoints = [];
  let defaultDepths = 0;
  let skipped = 0;
  for (const item of simpleItems(json.mission.items, notes)) {
    const p = item.params ?? [];
    if (item.command === MAV_CMD.DO_CHANGE_SPEED) {
      if (Number.isFinite(p[1]) && p[1] > 0) speed = p[1];
      continue;
    }
    const nav = [MAV_CMD.WAYPOINT, MAV_CMD.SPLINE_WAYPOINT, MAV_CMD.LOITER_UNLIM, MAV_CMD.LOITER_TURNS, MAV_CMD.LOITER_TIME];
    if (!nav.includes(item.command) || !Number.isFinite(p[4]) || !Number.isFinite(p[5])) {
      skipped += 1;
      continue;
    }
    const w = makeWaypoint(p[4], p[5], { ...defaults, speed_mps: speed });
    if (Number.isFinite(p[6]) && p[6] < 0) w.depth_m = -p[6];
    else defaultDepths += 1;
    const radius = Math.max(minHoldRadiusM, Math.abs(finite(item.command === MAV_CMD.WAYPOINT ? p[1] : p[2], 0)));
    if (item.command === MAV_CMD.WAYPOINT && p[0] > 0) w.hold = { duration_s: p[0], radius_m: radius };
    if (item.command === MAV_CMD.LOITER_TIME) w.hold = { duration_s: finite(p[0], null), radius_m: radius };
    if (item.command === MAV_CMD.LOITER_UNLIM) w.hold = { duration_s: null, radius_m: radius };
    if (item.command === MAV_CMD.LOITER_TURNS) notes.push(`a loiter of turns at #${waypoints.length + 1} became a plain waypoint`);
    waypoints.push(w);
  }
  if (!waypoints.length) throw new Error('the plan has no waypoints Kelpie can fly');
  if (defaultDepths) notes.push(`${defaultDepths} waypoint(s) had no depth (altitude 0 or above): given ${defaults.depth_m} m`);
  if (skipped) notes.push(`${skipped} item(s) that are not waypoints were left out`);
  return { plan: { plan_id, waypoints }, notes };
}
