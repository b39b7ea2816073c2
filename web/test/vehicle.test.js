import { test } from 'node:test';
import assert from 'node:assert/strict';
import { SAM, modelFrom, powerW } from '../model/vehicle.js';

test('a vehicle\'s reported figures replace SAM\'s, missing or bad ones keep them', () => {
  const m = modelFrom({
    max_depth_m: 50, battery_capacity_wh: 1000, hotel_power_w: null, drag_quadratic_n_per_mps2: 'x',
    sensors: ['sidescan'], sensor_power_w: { sidescan: 12, broken: null },
  });
  assert.equal(m.max_depth_m, 50);
  assert.equal(m.battery_capacity_wh, 1000);
  assert.equal(m.hotel_power_w, SAM.hotel_power_w);
  assert.equal(m.drag_quadratic_n_per_mps2, SAM.drag_quadratic_n_per_mps2);
  assert.deepEqual([...m.sensors], ['sidescan']);
  assert.deepEqual({ ...m.sensor_power_w }, { sidescan: 12 });
  assert.ok(powerW(m, 1, ['sidescan']) > powerW(SAM, 1, ['sidescan']), 'its sidescan draws more');
});

test('no figures, or a battery of no capacity, leave SAM\'s model', () => {
  assert.equal(modelFrom(null), SAM);
  assert.equal(modelFrom({ battery_capacity_wh: 0 }).battery_capacity_wh, SAM.battery_capacity_wh);
});
