import { test } from 'node:test';
import assert from 'node:assert/strict';
import { diffPlans, describeDiff } from '../model/plan-diff.js';
import { toGeo } from '../model/geo.js';

const ORIGIN = { lat: 58.249721, lon: 11.44624 };
const wp = (n, e, depth_m = 2) => ({ ...toGeo(ORIGIN, n, e), depth_m, speed_mps: 1, sensors: ['sidescan'], hold: null });
const plan = (...waypoints) => ({ plan_id: 'p', waypoints });

test('the same plan has no changes', () => {
  const a = plan(wp(0, 0), wp(50, 0));
  const d = diffPlans(a, structuredClone(a));
  assert.equal(d.same, true);
  assert.equal(describeDiff(d), 'no waypoint changes');
});

test('an inserted waypoint is one addition, not every later waypoint moved', () => {
  const d = diffPlans(plan(wp(0, 0), wp(50, 0), wp(50, 50)), plan(wp(0, 0), wp(25, 10), wp(50, 0), wp(50, 50)));
  assert.deepEqual(d.added, [{ index: 1 }]);
  assert.deepEqual(d.removed, []);
  assert.deepEqual(d.moved, []);
});

test('a removed, a moved and a deeper waypoint are told apart', () => {
  const d = diffPlans(plan(wp(0, 0), wp(50, 0), wp(50, 50), wp(0, 50)), plan(wp(0, 0), wp(50, 12), wp(0, 50, 4)));
  assert.equal(d.removed.length, 1);
  assert.equal(d.moved.length, 1);
  assert.ok(Math.abs(d.moved[0].distance_m - 12) < 0.1);
  assert.deepEqual(d.changed, [{ index: 2, fields: ['depth_m'] }]);
  assert.match(describeDiff(d), /1 removed.*1 moved \(#2 by 12\.0 m\).*depth_m of #3 changed/);
});
