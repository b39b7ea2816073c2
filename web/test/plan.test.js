import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  emptyPlan, appendWaypoint, insertWaypoint, moveWaypoint, removeWaypoint, reorderWaypoint, updateWaypoint,
  checkPlan, planBudget, toMissionJson, fromMissionJson, parseFieldPath, reasonOf, legLengthsM,
} from '../model/plan.js';
import { toGeo } from '../model/geo.js';
import { SAM, powerW } from '../model/vehicle.js';

const ORIGIN = { lat: 58.249721, lon: 11.44624 };
const at = (n, e) => toGeo(ORIGIN, n, e);

function square() {
  let plan = emptyPlan('square');
  for (const [n, e] of [[0, 0], [100, 0], [100, 100]]) {
    const p = at(n, e);
    plan = appendWaypoint(plan, p.lat, p.lon);
  }
  return plan;
}

test('editing returns new plans and leaves the old one alone', () => {
  const plan = square();
  const moved = moveWaypoint(plan, 1, 1, 2);
  assert.notEqual(moved, plan);
  assert.deepEqual([moved.waypoints[1].lat, moved.waypoints[1].lon], [1, 2]);
  assert.notEqual(plan.waypoints[1].lat, 1);
  const p = at(50, 0);
  const inserted = insertWaypoint(plan, 1, p.lat, p.lon);
  assert.equal(inserted.waypoints.length, 4);
  assert.equal(inserted.waypoints[1].lat, p.lat);
  assert.equal(removeWaypoint(plan, 0).waypoints.length, 2);
  const reordered = reorderWaypoint(plan, 2, 0);
  assert.equal(reordered.waypoints[0], plan.waypoints[2]);
  assert.equal(reorderWaypoint(plan, 0, 5), plan, 'out of range is no change');
});

test('a new waypoint copies its neighbour\'s depth, speed and sensors', () => {
  let plan = updateWaypoint(square(), 2, { depth_m: 4.5, speed_mps: 1.4, sensors: ['camera'] });
  plan = appendWaypoint(plan, 58.26, 11.45);
  assert.equal(plan.waypoints[3].depth_m, 4.5);
  assert.equal(plan.waypoints[3].speed_mps, 1.4);
  assert.deepEqual(plan.waypoints[3].sensors, ['camera']);
});

test('local checks name the field the way the gateway does', () => {
  assert.deepEqual(checkPlan(emptyPlan('x')).map((p) => p.field), ['waypoints']);
  let plan = updateWaypoint(square(), 1, { depth_m: -1, speed_mps: 0 });
  plan = updateWaypoint(plan, 2, { hold: { duration_s: -3, radius_m: 10 } });
  assert.deepEqual(checkPlan(plan).map((p) => p.field), ['waypoints[1].depth_m', 'waypoints[1].speed_mps', 'waypoints[2].hold.duration_s']);
  assert.deepEqual(checkPlan(updateWaypoint(square(), 1, { depth_m: 25 })), [], 'the vehicle\'s depth limit is the gateway\'s to check');
});

test('length, duration and energy follow the legs, the speeds and the holds', () => {
  const plan = updateWaypoint(square(), 2, { hold: { duration_s: 60, radius_m: 10 } });
  const legs = legLengthsM(plan);
  assert.ok(Math.abs(legs[0] - 100) < 0.5 && Math.abs(legs[1] - 100) < 0.5, JSON.stringify(legs));
  const start = at(-50, 0);
  const b = planBudget(plan, { start, batteryFraction: 0.9 });
  assert.ok(Math.abs(b.length_m - 200) < 1, `${b.length_m}`);
  assert.ok(Math.abs(b.transit_m - 50) < 0.5);
  assert.ok(Math.abs(b.duration_s - (250 + 60)) < 1, `${b.duration_s}`);
  const cruise = (powerW(SAM, 1, ['sidescan']) * 250) / 3600;
  assert.ok(b.energy_wh > cruise && b.energy_wh < cruise + 1, `${b.energy_wh} vs ${cruise}`);
  assert.ok(Math.abs(b.battery_left_fraction - (0.9 - b.energy_wh / 500)) < 1e-12);
  const forever = planBudget(updateWaypoint(plan, 2, { hold: { duration_s: null, radius_m: 10 } }));
  assert.equal(forever.holdsUntilStopped, 1);
});

test('the power model is SAM as simulated: about 32 W at 1 m/s with the sidescan', () => {
  assert.ok(Math.abs(powerW(SAM, 1, ['sidescan']) - (15 + 8 + 3.3 / 0.35)) < 1e-9);
});

test('the gateway JSON leaves out an absent hold and a hold without duration', () => {
  let plan = updateWaypoint(square(), 1, { hold: { duration_s: null, radius_m: 8 } });
  plan = updateWaypoint(plan, 2, { hold: { duration_s: 20, radius_m: 6 } });
  const json = toMissionJson(plan);
  assert.equal('hold' in json.waypoints[0], false);
  assert.deepEqual(json.waypoints[1].hold, { radius_m: 8 });
  assert.deepEqual(json.waypoints[2].hold, { duration_s: 20, radius_m: 6 });
  assert.deepEqual(fromMissionJson(json), plan);
  assert.equal(fromMissionJson({ plan_id: 'i', inspection: {} }), null);
});

test('a 422 field path points at a waypoint and its field', () => {
  assert.deepEqual(parseFieldPath('waypoints[2].depth_m'), { index: 2, field: 'depth_m' });
  assert.deepEqual(parseFieldPath('waypoints[0].hold.radius_m'), { index: 0, field: 'hold.radius_m' });
  assert.deepEqual(parseFieldPath('waypoints[4]'), { index: 4, field: null });
  assert.deepEqual(parseFieldPath('inspection.farm.spacing_m'), { index: null, field: 'inspection.farm.spacing_m' });
  assert.equal(reasonOf('waypoints[2].depth_m: 25.0 exceeds the vehicle\'s 20.0 m', 'waypoints[2].depth_m'), '25.0 exceeds the vehicle\'s 20.0 m');
});
