import { test } from 'node:test';
import assert from 'node:assert/strict';
import { covarianceEllipse, ellipseRing, lineBand, matchPriorBuoys } from '../model/farm-map.js';
import { toGeo, toLocal } from '../model/geo.js';

const ORIGIN = { lat: 58.249721, lon: 11.44624 };

test('a covariance gives its 2-sigma axes and their direction', () => {
  const round = covarianceEllipse([[0.04, 0], [0, 0.04]]);
  assert.ok(Math.abs(round.major_m - 0.4) < 1e-12 && Math.abs(round.minor_m - 0.4) < 1e-12);
  const east = covarianceEllipse([[0.01, 0], [0, 0.09]]);
  assert.ok(Math.abs(east.major_m - 0.6) < 1e-12 && Math.abs(east.minor_m - 0.2) < 1e-12);
  assert.equal(east.orientation_deg, 90);
  const diagonal = covarianceEllipse([[0.05, 0.04], [0.04, 0.05]]);
  assert.ok(Math.abs(diagonal.orientation_deg - 45) < 1e-9, `${diagonal.orientation_deg}`);
  assert.ok(Math.abs(diagonal.major_m - 2 * Math.sqrt(0.09)) < 1e-12);
});

test('the ring lies on the ellipse', () => {
  const e = { major_m: 2, minor_m: 1, orientation_deg: 90 };
  const ring = ellipseRing(ORIGIN, e, 4).map((p) => toLocal(ORIGIN, p.lat, p.lon));
  assert.ok(Math.abs(ring[0].east_m - 2) < 1e-6 && Math.abs(ring[0].north_m) < 1e-6, JSON.stringify(ring[0]));
  assert.ok(Math.abs(Math.abs(ring[1].north_m) - 1) < 1e-6);
});

test('a line\'s band is its lateral sigma either side', () => {
  const line = { start: toGeo(ORIGIN, 0, 0), end: toGeo(ORIGIN, 30, 0), lateral_std_m: 0.5 };
  const ring = lineBand(line).map((p) => toLocal(ORIGIN, p.lat, p.lon));
  assert.ok(Math.abs(ring[0].east_m - 1) < 1e-6 && Math.abs(ring[3].east_m + 1) < 1e-6);
});

test('each prior buoy is matched to the nearest estimate once', () => {
  const prior = [toGeo(ORIGIN, 0, 0), toGeo(ORIGIN, 0, 14)];
  const est = [toGeo(ORIGIN, 1, 13), toGeo(ORIGIN, 0.5, 0.5), toGeo(ORIGIN, 200, 0)];
  const m = matchPriorBuoys(prior, est);
  assert.equal(m.length, 2);
  assert.equal(m.find((x) => x.prior === prior[0]).estimate, est[1]);
  assert.equal(m.find((x) => x.prior === prior[1]).estimate, est[0]);
});
