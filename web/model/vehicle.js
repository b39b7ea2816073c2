// The vehicle as the page's estimates see it: its own figures from the gateway
// (GET /api/vehicles/{id}/limits) where it gave them, else SAM's limits and the energy model of
// Kelpie's simulator (vehicle-agent sim/world.rs, sim/dynamics.rs). Data and pure functions.

/** SAM as Kelpie flies and simulates it. */
export const SAM = Object.freeze({
  /** mission::limits SAM_MAX_DEPTH_M; the gateway's validation, not the page's, enforces it. */
  max_depth_m: 20,
  max_speed_mps: 2,
  min_speed_mps: 0.3,
  sensors: Object.freeze(['sidescan', 'camera']),
  /** mission::limits MIN_HOLD_RADIUS_M: the widest arrival tolerance. */
  min_hold_radius_m: 5,
  /** sim/world.rs BATTERY_CAPACITY_WH (assumed Li-ion pack). */
  battery_capacity_wh: 500,
  /** sim/world.rs HOTEL_POWER_W: electronics, computers, sensors. */
  hotel_power_w: 15,
  /** sim/world.rs SONAR_POWER_W while the sidescan pings. */
  sensor_power_w: Object.freeze({ sidescan: 8, camera: 0 }),
  /** sim/dynamics.rs surge drag: quadratic N/(m/s)^2 and linear N/(m/s). */
  drag_quadratic_n_per_mps2: 3.0,
  drag_linear_n_per_mps: 0.3,
  /** sim/world.rs PROPULSION_EFFICIENCY, shaft to water. */
  propulsion_efficiency: 0.35,
});

/** The figures of the page's model a vehicle's limits may give. */
const MODEL_FIELDS = Object.freeze(['max_depth_m', 'max_speed_mps', 'min_speed_mps', 'min_hold_radius_m', 'battery_capacity_wh',
  'hotel_power_w', 'drag_quadratic_n_per_mps2', 'drag_linear_n_per_mps', 'propulsion_efficiency']);

/**
 * The model of a vehicle from its reported limits (the gateway's `/limits` answer): each figure it
 * gives (a finite number; a positive one for the battery) replaces SAM's, the rest stay SAM's.
 */
export function modelFrom(limits) {
  if (!limits || typeof limits !== 'object') return SAM;
  const model = { ...SAM };
  for (const key of MODEL_FIELDS) {
    if (Number.isFinite(limits[key])) model[key] = limits[key];
  }
  if (!(model.battery_capacity_wh > 0)) model.battery_capacity_wh = SAM.battery_capacity_wh;
  if (Array.isArray(limits.sensors) && limits.sensors.every((s) => typeof s === 'string')) model.sensors = Object.freeze([...limits.sensors]);
  if (limits.sensor_power_w && typeof limits.sensor_power_w === 'object') {
    model.sensor_power_w = Object.freeze(Object.fromEntries(Object.entries(limits.sensor_power_w).filter(([, w]) => Number.isFinite(w))));
  }
  return Object.freeze(model);
}

/** Speed assumed while holding station (slow circles back to the station), m/s. */
export const HOLD_SPEED_MPS = 0.5;
/** Battery kept in reserve when judging whether a plan fits, fraction of capacity. */
export const BATTERY_RESERVE_FRACTION = 0.2;

/** Electrical power at a steady speed with the given sensors on, W. */
export function powerW(model, speed_mps, sensors = []) {
  const v = Math.abs(speed_mps);
  const dragN = model.drag_quadratic_n_per_mps2 * v * v + model.drag_linear_n_per_mps * v;
  const sensorW = sensors.reduce((sum, name) => sum + (model.sensor_power_w[name] ?? 0), 0);
  return model.hotel_power_w + sensorW + (dragN * v) / model.propulsion_efficiency;
}
