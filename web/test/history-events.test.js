import { test } from 'node:test';
import assert from 'node:assert/strict';
import { createHistory, push, undo, redo, canUndo, canRedo } from '../model/history.js';
import { fromAudit, fromVehicle, filterEvents } from '../model/events.js';
import { describePoint, syncState, phaseOf } from '../model/mission-status.js';

test('undo and redo walk the states; a new edit drops the redo', () => {
  let h = createHistory('a');
  h = push(h, 'b');
  h = push(h, 'c');
  h = undo(h);
  assert.equal(h.present, 'b');
  assert.ok(canRedo(h));
  h = redo(h);
  assert.equal(h.present, 'c');
  h = push(undo(h), 'd');
  assert.equal(h.present, 'd');
  assert.equal(canRedo(h), false);
  assert.equal(undo(undo(undo(h))).present, 'a');
  assert.equal(canUndo(createHistory('x')), false);
});

test('events come newest first, filtered by vehicle and severity', () => {
  const events = [
    fromAudit({ id: 1, time_unix_s: 10, gateway: 'shore', who: 'op', vehicle_id: 'sim-1', action: 'command:start', outcome: 'accepted', effect: 'started' }),
    fromAudit({ id: 2, time_unix_s: 20, gateway: 'shore', who: 'op', vehicle_id: 'sim-2', action: 'command:stop', outcome: 'timeout' }),
    fromVehicle({ vehicle_id: 'sim-1', time_unix_s: 30, severity: 'critical', category: 'emergency', text: 'leak' }, 0),
  ];
  assert.deepEqual(filterEvents(events).map((e) => e.time_unix_s), [30, 20, 10]);
  assert.deepEqual(filterEvents(events, { vehicle: 'sim-1' }).map((e) => e.time_unix_s), [30, 10]);
  assert.deepEqual(filterEvents(events, { minSeverity: 'error' }).map((e) => e.severity), ['critical', 'error']);
  assert.match(events[0].text, /op@shore command:start accepted: started/);
});

test('mission points read as words; the hash decides whether the plans are the same', () => {
  assert.equal(describePoint({ type: 'line', line: 1, side: 'port', along_m: 12.4 }), 'line 1, port side, 12 m along');
  assert.equal(describePoint({ type: 'phase', name: 'gps_fix' }), 'gps fix');
  assert.equal(phaseOf({ type: 'line', line: 0, side: 'port', along_m: 0 }), 'line');
  assert.equal(syncState('ab', { state: 'running', hash: 'ab' }), 'same');
  assert.equal(syncState('ab', { state: 'running', hash: 'cd' }), 'differs');
  assert.equal(syncState('ab', { state: 'none', hash: null }), 'none');
  assert.equal(syncState(null, { state: 'ready', hash: 'cd' }), 'unknown');
});
