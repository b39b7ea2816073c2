import { test } from 'node:test';
import assert from 'node:assert/strict';
import { describeVehicles } from '../model/fleet-run.js';

test('each vehicle of a run is told by its lines, its stage, what it flew, its transit depth and why it was given up', () => {
  const run = {
    vehicles: [
      {
        vehicle_id: 'sim-1',
        assignments: [{ lines: [0, 1], stage: 'completed' }, { lines: [3], stage: 'flying' }],
        done: { 0: [true, true], 1: [true, true], 3: [true, false] },
        lost: null,
      },
      {
        vehicle_id: 'sim-2',
        assignments: [{ lines: [2, 3], stage: 'ended' }],
        done: { 2: [true, true] },
        transit_depth_m: 3,
        lost: 'it aborted its plan',
      },
    ],
  };
  assert.deepEqual(describeVehicles(run), [
    { id: 'sim-1', text: 'sim-1: lines 0, 1, 3; flying; flown 0, 1' },
    { id: 'sim-2', text: 'sim-2: lines 2, 3; ended; flown 2; transit at 3 m, given up: it aborted its plan' },
  ]);
  assert.deepEqual(describeVehicles({}), []);
});
