// What the page assumes of a vehicle the gateway gives no figures for: SAM's limits and the energy
// model of Kelpie's simulator (vehicle-agent sim/world.rs, sim/dynamics.rs). Data and pure functions.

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
