import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  reportIdFrom, pct, stretch, fmtDateTime, fmtLatLon, shiftText, summaryFigures, sideRows, lineRows,
  buoyChangeRows, missingPriorRows, vehicleRows, errorText, summaryLine, featureStyle, drawOrder, featureLabel, LEGEND,
} from '../model/inspection-report.js';

const side = (s, share, uncovered, vehicles = ['sim-1']) => ({
  side: s, vehicles, passed: true, inspected_share: share, seen_share: share - 0.05, uncovered_m: uncovered,
});

/** A report as the gateway answers it: two lines, one buoy of the prior missing, a previous visit. */
const REPORT = {
  id: 'visit-2',
  made_unix_s: 1797516207,
  state: 'completed',
  kept: true,
  farm: { center_lat: 58.250798, center_lon: 11.450549, heading_deg: 6, lines: 2, line_length_m: 28, spacing_m: 10, buoys_per_line: 3, rope_depth_m: 2 },
  previous_visit: 'visit-1',
  vehicles: [
    { vehicle_id: 'sim-1', plans: [{ plan_id: 'visit-2/1', revision: 3, hash: 'ab', accepted_unix_s: 1797515000, issued_by: 'ops', lines: [0] }], from_unix_s: 1797515000, to_unix_s: 1797516000, lost: null },
    { vehicle_id: 'sim-2', plans: [], from_unix_s: null, to_unix_s: null, lost: 'it aborted its plan' },
  ],
  lines: [
    { line: 0, length_m: 28, sides: [side('port', 1, []), side('starboard', 0.75, [[18, 25]])], inspected: false, rope_not_seen_m: [[18, 24.5]], bow_m: 3.4, sagging: true },
    { line: 1, length_m: 28, sides: [side('port', 0.96, []), side('starboard', 0.95, [], ['sim-1', 'sim-2'])], inspected: true, rope_not_seen_m: [], bow_m: null, sagging: false },
  ],
  lines_inspected: 1,
  uncovered_m: 7,
  buoys: {
    prior: [
      { line: 0, index: 0, prior_north_m: -14, prior_east_m: -5, found: 0, offset_m: 0.3 },
      { line: 0, index: 1, prior_north_m: 0, prior_east_m: -5, found: null, offset_m: null },
    ],
    found: 1,
    missing: 1,
    since_previous: [
      { status: 'seen', buoy: 0, previous_buoy: 4, moved_m: 0.2, moved_std_m: 0.3, moved: false },
      { status: 'new', buoy: 2 },
      { status: 'removed', previous_buoy: 7, north_m: 14.04, east_m: 5 },
      { status: 'seen', buoy: 1, previous_buoy: 5, moved_m: 2.345, moved_std_m: 0.41, moved: true },
    ],
    shift_since_previous_m: [0.4, -0.2],
  },
  map: { time_unix_s: 0, vehicles: [], buoys: [], lines: [] },
};

test('the page finds its visit in the address, and says why not', () => {
  assert.equal(reportIdFrom('?id=fleet-farm'), 'fleet-farm');
  assert.equal(reportIdFrom('?id=a%20b'), 'a b');
  assert.equal(reportIdFrom(''), null);
  assert.equal(reportIdFrom('?id='), null);
  assert.equal(errorText(404, 'no fleet inspection "x" on this gateway and no report kept of it'),
    'No such visit: no fleet inspection "x" on this gateway and no report kept of it.');
  assert.match(errorText(503, 'the store failed'), /HTTP 503/);
});

test('figures are written for a person', () => {
  assert.equal(pct(0.964), '96 %');
  assert.equal(pct(undefined), '–');
  assert.equal(stretch([18, 25]), '18.0–25.0 m (7.0 m)');
  assert.equal(fmtDateTime(0), '1970-01-01 00:00:00 UTC');
  assert.equal(fmtDateTime(null), '–');
  assert.equal(fmtLatLon(58.250798, -11.45), '58.250798° N, 11.450000° W');
  assert.equal(shiftText([0.4, -0.2]), '0.45 m (0.40 m north, -0.20 m east)');
});

test('the summary counts lines, uncovered metres and the buoys against the prior and the previous visit', () => {
  const figures = Object.fromEntries(summaryFigures(REPORT).map((f) => [f.key, f.value]));
  assert.deepEqual(figures, {
    lines: '1 of 2',
    uncovered: '7.0 m',
    'buoys-found': '1 of 2',
    'buoys-missing': '1',
    moved: '1',
    removed: '1',
    new: '1',
    shift: '0.45 m (0.40 m north, -0.20 m east)',
  });
  const first = Object.fromEntries(summaryFigures({ ...REPORT, previous_visit: null, buoys: { ...REPORT.buoys, since_previous: [] } }).map((f) => [f.key, f.value]));
  assert.equal(first.moved, 'no previous visit');
  assert.equal(first.shift, 'no previous visit');
});

test('every line has a row for each side, with its stretches and vehicles', () => {
  const rows = sideRows(REPORT);
  assert.deepEqual(rows.map((r) => `${r.line} ${r.side}`), ['0 port', '0 starboard', '1 port', '1 starboard']);
  assert.deepEqual(rows[1], { line: 0, side: 'starboard', inspected: '75 %', seen: '70 %', uncovered: ['18.0–25.0 m (7.0 m)'], vehicles: 'sim-1', passed: true });
  assert.deepEqual(rows[0].uncovered, ['none']);
  assert.equal(rows[3].vehicles, 'sim-1, sim-2');
  const unpassed = sideRows({ lines: [{ line: 4, sides: [] }] });
  assert.deepEqual(unpassed.map((r) => r.uncovered[0]), ['not passed', 'not passed']);
});

test('each line tells its bow, sag and rope not seen', () => {
  assert.deepEqual(lineRows(REPORT), [
    { line: 0, length: '28.0 m', inspected: 'no', bow: '3.40 m', sagging: 'yes', ropeNotSeen: ['18.0–24.5 m (6.5 m)'] },
    { line: 1, length: '28.0 m', inspected: 'yes', bow: 'not measured', sagging: 'no', ropeNotSeen: ['none'] },
  ]);
});

test('buoy changes list the moved, removed and new, and the prior buoys missing', () => {
  assert.deepEqual(buoyChangeRows(REPORT), [
    { status: 'moved', buoy: '1', previous: '5', text: 'moved by 2.35 ± 0.41 m' },
    { status: 'removed', buoy: '–', previous: '7', text: 'removed (was 14.0 m north, 5.0 m east of the centre)' },
    { status: 'new', buoy: '2', previous: '–', text: 'new' },
  ]);
  assert.deepEqual(missingPriorRows(REPORT), [{ line: 0, index: 1, where: '0.0 m north, -5.0 m east of the centre' }]);
});

test('vehicles carry their plan revisions and why one was given up', () => {
  const [one, two] = vehicleRows(REPORT);
  assert.deepEqual(one.plans, [{ plan_id: 'visit-2/1', revision: '3', accepted: fmtDateTime(1797515000), issued_by: 'ops', lines: '0' }]);
  assert.equal(one.lost, null);
  assert.equal(two.lost, 'it aborted its plan');
  assert.equal(two.from, '–');
});

test('a Reports list entry sums up the visit', () => {
  const line = summaryLine({
    id: 'visit-2', made_unix_s: 0, state: 'completed', lines: 2, lines_inspected: 1, uncovered_m: 7, buoys_found: 5,
    buoys_missing: 1, buoys_moved: 1, buoys_removed: 0, previous_visit: 'visit-1', vehicles: ['sim-1', 'sim-2'],
  });
  assert.equal(line, 'completed; 1970-01-01 00:00:00 UTC; 1 of 2 lines inspected; 7.0 m uncovered; buoys 5 found, 1 missing; 1 moved, 0 removed since visit-1; sim-1, sim-2');
});

test('map marks differ by status, buoys are drawn last, and every legend entry has its own mark', () => {
  assert.match(featureStyle({ kind: 'buoy', status: 'moved' }).className, /report-buoy report-buoy-moved/);
  assert.equal(featureStyle({ kind: 'buoy', status: 'removed' }).fillOpacity, 0, 'a removed buoy is hollow');
  assert.equal(featureStyle({ kind: 'prior_buoy', status: 'missing' }).shape, 'circle');
  assert.equal(featureStyle({ kind: 'uncovered' }).shape, 'line');
  const classes = LEGEND.map((l) => featureStyle(l.properties).className);
  assert.equal(new Set(classes).size, LEGEND.length);
  const kinds = drawOrder([{ properties: { kind: 'buoy' } }, { properties: { kind: 'uncovered' } }, { properties: { kind: 'line' } }])
    .map((f) => f.properties.kind);
  assert.deepEqual(kinds, ['line', 'uncovered', 'buoy']);
  assert.equal(featureLabel({ kind: 'buoy', status: 'moved', buoy: 3, moved_m: 1.5, moved_std_m: 0.25, detections: 4 }), 'Buoy 3: moved by 1.50 ± 0.25 m (4 detections)');
  assert.equal(featureLabel({ kind: 'uncovered', line: 0, side: 'port', from_m: 2, to_m: 5 }), 'Line 0 port: uncovered 2.0–5.0 m (3.0 m)');
});
