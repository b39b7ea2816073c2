import { test } from 'node:test';
import assert from 'node:assert/strict';
import { planToGeoJson, planFromGeoJson, planFromQgc } from '../model/plan-files.js';

const plan = {
  plan_id: 'survey-a',
  waypoints: [
    { lat: 58.25, lon: 11.45, depth_m: 2, speed_mps: 1, sensors: ['sidescan'], hold: null },
    { lat: 58.251, lon: 11.451, depth_m: 3, speed_mps: 1.2, sensors: [], hold: { duration_s: 30, radius_m: 10 } },
  ],
};

test('a plan survives GeoJSON both ways', () => {
  const json = JSON.parse(JSON.stringify(planToGeoJson(plan)));
  assert.equal(json.features[0].geometry.type, 'LineString');
  assert.deepEqual(json.features[1].geometry.coordinates, [11.45, 58.25], 'GeoJSON is lon, lat');
  assert.deepEqual(planFromGeoJson(json).plan, plan);
});

test('a bare LineString becomes waypoints with the defaults', () => {
  const line = { type: 'Feature', geometry: { type: 'LineString', coordinates: [[11.45, 58.25], [11.46, 58.26]] }, properties: {} };
  const { plan: p, notes } = planFromGeoJson(line, { defaults: { depth_m: 1.5, speed_mps: 0.8, sensors: [] } });
  assert.equal(p.waypoints.length, 2);
  assert.equal(p.waypoints[1].depth_m, 1.5);
  assert.equal(notes.length, 1);
  assert.throws(() => planFromGeoJson({ type: 'Polygon' }), /not a GeoJSON/);
});

test('a QGroundControl plan gives its waypoints, speeds, depths and loiters', () => {
  const qgc = {
    fileType: 'Plan', version: 1, groundStation: 'QGroundControl',
    mission: {
      cruiseSpeed: 1.1, plannedHomePosition: [58.25, 11.45, 0], version: 2,
      items: [
        { type: 'SimpleItem', command: 16, frame: 3, params: [0, 0, 0, null, 58.2501, 11.4501, -2.5] },
        { type: 'SimpleItem', command: 178, frame: 2, params: [1, 0.7, -1, 0, 0, 0, 0] },
        { type: 'SimpleItem', command: 19, frame: 3, params: [45, 0, 12, 0, 58.2502, 11.4502, -3] },
        { type: 'ComplexItem', complexItemType: 'survey', TransectStyleComplexItem: { Items: [
          { type: 'SimpleItem', command: 16, frame: 3, params: [0, 0, 0, null, 58.2503, 11.4503, 10] },
        ] } },
        { type: 'SimpleItem', command: 20, frame: 2, params: [0, 0, 0, 0, 0, 0, 0] },
      ],
    },
  };
  const { plan: p, notes } = planFromQgc(JSON.stringify(qgc), { defaults: { depth_m: 2, speed_mps: 1, sensors: ['sidescan'] } });
  assert.equal(p.waypoints.length, 3);
  assert.equal(p.waypoints[0].depth_m, 2.5);
  assert.equal(p.waypoints[0].speed_mps, 1.1);
  assert.equal(p.waypoints[1].speed_mps, 0.7);
  assert.deepEqual(p.waypoints[1].hold, { duration_s: 45, radius_m: 12 });
  assert.equal(p.waypoints[2].depth_m, 2, 'altitude above the surface: the default depth');
  assert.ok(notes.some((n) => /no depth/.test(n)) && notes.some((n) => /not waypoints/.test(n)), notes.join('; '));
  assert.throws(() => planFromQgc('{"fileType": "Fence"}'), /not a QGroundControl plan/);
});
