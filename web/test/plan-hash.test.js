import { test } from 'node:test';
import assert from 'node:assert/strict';
import { createHash } from 'node:crypto';
import { canonicalPlanJson, planHash, floatText } from '../model/plan-hash.js';

test('floats are written as serde_json writes them', () => {
  assert.equal(floatText(2), '2.0');
  assert.equal(floatText(-0), '-0.0');
  assert.equal(floatText(58.249721), '58.249721');
  assert.equal(floatText(0.1 + 0.2), '0.30000000000000004');
});

test('a waypoint plan in the vehicle\'s field order, with absent holds and durations left out', () => {
  const plan = {
    plan_id: 'p1',
    waypoints: [
      { sensors: ['sidescan'], speed_mps: 1, depth_m: 2, lon: 11.45, lat: 58.25, hold: null },
      { lat: 58.26, lon: 11.46, depth_m: 2.5, speed_mps: 1, sensors: [], hold: { radius_m: 10, duration_s: null } },
    ],
  };
  assert.equal(canonicalPlanJson(plan),
    '{"plan_id":"p1","waypoints":[{"lat":58.25,"lon":11.45,"depth_m":2.0,"speed_mps":1.0,"sensors":["sidescan"]},'
    + '{"lat":58.26,"lon":11.46,"depth_m":2.5,"speed_mps":1.0,"sensors":[],"hold":{"radius_m":10.0}}]}');
});

test('an inspection keeps its counts as integers', () => {
  const plan = {
    plan_id: 'inspect',
    inspection: {
      standoff_m: 3, speed_mps: 1, depth_m: 1,
      farm: { rope_depth_m: 2, buoys_per_line: 3, spacing_m: 10, line_length_m: 28, lines: 2, heading_deg: 6, center_lon: 11.450549, center_lat: 58.250798 },
    },
  };
  assert.equal(canonicalPlanJson(plan),
    '{"plan_id":"inspect","inspection":{"farm":{"center_lat":58.250798,"center_lon":11.450549,"heading_deg":6.0,'
    + '"lines":2,"line_length_m":28.0,"spacing_m":10.0,"buoys_per_line":3,"rope_depth_m":2.0},'
    + '"depth_m":1.0,"speed_mps":1.0,"standoff_m":3.0}}');
});

test("a fleet inspection's share keeps its lines and transit depth in the vehicle's order", () => {
  const plan = {
    plan_id: 'fleet/1',
    inspection: {
      transit_depth_m: 3, lines: [1, 2], standoff_m: 3, speed_mps: 1, depth_m: 1,
      farm: { rope_depth_m: 2, buoys_per_line: 3, spacing_m: 10, line_length_m: 28, lines: 4, heading_deg: 6, center_lon: 11.45, center_lat: 58.25 },
    },
  };
  assert.equal(canonicalPlanJson(plan),
    '{"plan_id":"fleet/1","inspection":{"farm":{"center_lat":58.25,"center_lon":11.45,"heading_deg":6.0,'
    + '"lines":4,"line_length_m":28.0,"spacing_m":10.0,"buoys_per_line":3,"rope_depth_m":2.0},'
    + '"depth_m":1.0,"speed_mps":1.0,"standoff_m":3.0,"lines":[1,2],"transit_depth_m":3.0}}');
  const single = { plan_id: 'p', inspection: { ...plan.inspection, lines: null, transit_depth_m: null } };
  assert.ok(!canonicalPlanJson(single).includes('transit_depth_m'));
  assert.ok(!canonicalPlanJson(single).includes('"lines":null'));
});

test('the hash is the SHA-256 of the canonical JSON', async () => {
  const plan = { plan_id: 'p', waypoints: [{ lat: 1, lon: 2, depth_m: 3, speed_mps: 1, sensors: [] }] };
  const expected = createHash('sha256').update(canonicalPlanJson(plan)).digest('hex');
  assert.equal(await planHash(plan), expected);
});
