import { test } from 'node:test';
import assert from 'node:assert/strict';
import { priorFromEndBuoys, priorGeometry, endBuoysOfPrior, priorFromGeoJson, priorToGeoJson, inspectionJson } from '../model/farm.js';
import { toGeo, toLocal, distanceM } from '../model/geo.js';

const ORIGIN = { lat: 58.249721, lon: 11.44624 };
/** The Kristineberg prior of the README's curl example. */
const KRISTINEBERG = {
  center_lat: 58.250798, center_lon: 11.450549, heading_deg: 6, lines: 2, line_length_m: 28,
  spacing_m: 10, buoys_per_line: 3, rope_depth_m: 2,
};

test('lines run port to starboard with buoys evenly from start to end, as the vehicle places them', () => {
  const lines = priorGeometry(KRISTINEBERG);
  assert.equal(lines.length, 2);
  assert.equal(lines[0].buoys.length, 3);
  assert.ok(Math.abs(distanceM(lines[0].start, lines[0].end) - 28) < 0.05);
  const c = { lat: KRISTINEBERG.center_lat, lon: KRISTINEBERG.center_lon };
  const m0 = toLocal(c, lines[0].buoys[1].lat, lines[0].buoys[1].lon);
  // Line 0 lies 5 m to port (west-ish) of the centre for a heading of 6 degrees.
  assert.ok(Math.abs(m0.east_m + 5 * Math.cos(6 * Math.PI / 180)) < 0.01, JSON.stringify(m0));
  assert.ok(Math.abs(distanceM(lines[0].buoys[1], lines[1].buoys[1]) - 10) < 0.02);
});

test('the first line\'s end buoys give back the prior', () => {
  for (const side of ['starboard', 'port']) {
    const { a, b } = endBuoysOfPrior(KRISTINEBERG, side);
    const prior = priorFromEndBuoys(a, b, { lines: 2, spacing_m: 10, buoys_per_line: 3, rope_depth_m: 2, side });
    assert.ok(distanceM({ lat: prior.center_lat, lon: prior.center_lon }, { lat: KRISTINEBERG.center_lat, lon: KRISTINEBERG.center_lon }) < 0.05, side);
    assert.ok(Math.abs(prior.heading_deg - 6) < 0.02, `${side}: ${prior.heading_deg}`);
    assert.ok(Math.abs(prior.line_length_m - 28) < 0.02);
  }
});

test('buoys placed due north of each other make a farm heading north, lines to the east', () => {
  const a = toGeo(ORIGIN, 100, 250);
  const b = toGeo(ORIGIN, 130, 250);
  const prior = priorFromEndBuoys(a, b, { lines: 3, spacing_m: 8, buoys_per_line: 4, rope_depth_m: 1.5, side: 'starboard' });
  assert.equal(prior.heading_deg, 0);
  const centre = toLocal(ORIGIN, prior.center_lat, prior.center_lon);
  assert.ok(Math.abs(centre.north_m - 115) < 0.01 && Math.abs(centre.east_m - 258) < 0.01, JSON.stringify(centre));
  const json = inspectionJson('inspect-a', prior, { depth_m: 1, speed_mps: 1, standoff_m: 3 });
  assert.equal(json.inspection.farm.lines, 3);
  assert.equal(json.inspection.standoff_m, 3);
});

test('a GeoJSON of lines and buoys becomes the prior it was drawn from', () => {
  const { prior, notes } = priorFromGeoJson(JSON.parse(JSON.stringify(priorToGeoJson(KRISTINEBERG))));
  assert.deepEqual(notes, []);
  assert.equal(prior.lines, 2);
  assert.equal(prior.buoys_per_line, 3);
  assert.ok(Math.abs(prior.heading_deg - 6) < 0.02, `${prior.heading_deg}`);
  assert.ok(Math.abs(prior.spacing_m - 10) < 0.02);
  assert.ok(Math.abs(prior.line_length_m - 28) < 0.02);
  assert.ok(distanceM({ lat: prior.center_lat, lon: prior.center_lon }, { lat: KRISTINEBERG.center_lat, lon: KRISTINEBERG.center_lon }) < 0.05);
  assert.throws(() => priorFromGeoJson({ type: 'FeatureCollection', features: [] }), /no farm lines/);
});
