import { test } from 'node:test';
import assert from 'node:assert/strict';
import { toLocal, toGeo, originFrom, distanceM, greatCircleM, bearingDeg, destinationPoint, formatLatLon } from '../model/geo.js';

const ORIGIN = { lat: 58.249721, lon: 11.44624 };

test('local and geo are inverse, as the vehicle frame is', () => {
  const p = toGeo(ORIGIN, 120, 253);
  const back = toLocal(ORIGIN, p.lat, p.lon);
  assert.ok(Math.abs(back.north_m - 120) < 1e-9 && Math.abs(back.east_m - 253) < 1e-9);
});

test('the frame origin is recovered from a point and its local coordinates', () => {
  const p = toGeo(ORIGIN, -340, 1250);
  const o = originFrom(p.lat, p.lon, -340, 1250);
  const err = toLocal(ORIGIN, o.lat, o.lon);
  assert.ok(Math.hypot(err.north_m, err.east_m) < 1e-3, JSON.stringify(err));
});

test('distance and bearing agree with the local frame over a farm', () => {
  const p = toGeo(ORIGIN, 100, 100);
  assert.ok(Math.abs(distanceM(ORIGIN, p) - Math.SQRT2 * 100) < 1e-6);
  assert.ok(Math.abs(greatCircleM(ORIGIN, p) - Math.SQRT2 * 100) < 0.5);
  assert.ok(Math.abs(bearingDeg(ORIGIN, p) - 45) < 0.2);
  const q = destinationPoint(ORIGIN, 50, 270);
  const local = toLocal(ORIGIN, q.lat, q.lon);
  assert.ok(Math.abs(local.east_m + 50) < 0.2 && Math.abs(local.north_m) < 0.2);
});

test('positions are written with hemispheres', () => {
  assert.equal(formatLatLon(58.2497, -11.5, 4), '58.2497° N, 11.5000° W');
});
