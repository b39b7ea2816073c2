// A visit's inspection report as the gateway answers it (`GET /api/fleet-inspections/{id}/report`,
// its GeoJSON and the `/api/inspection-reports` list), in words, rows and map styles for the
// printable report page and the Reports list. Pure: no DOM, no Leaflet.

export const SIDES = ['port', 'starboard'];

/** The visit id a report page was opened for (`report.html?id=ID`), or null. */
export function reportIdFrom(search) {
  const id = new URLSearchParams(search).get('id');
  return id && id.trim() ? id.trim() : null;
}

/** A share (0-1) as a whole percentage, `97 %`. */
export function pct(share) {
  return Number.isFinite(share) ? `${Math.round(share * 100)} %` : '–';
}

/** Metres with one decimal, `14.0 m`. */
export function metres(x, digits = 1) {
  return Number.isFinite(x) ? `${x.toFixed(digits)} m` : '–';
}

/** A stretch along a line, `18.0–25.0 m (7.0 m)`. */
export function stretch([from, to]) {
  return `${from.toFixed(1)}–${to.toFixed(1)} m (${(to - from).toFixed(1)} m)`;
}

/** A moment for the printed page, `2026-12-17 14:03:27 UTC` (the same wherever it is read). */
export function fmtDateTime(unixS) {
  if (!Number.isFinite(unixS)) return '–';
  return `${new Date(unixS * 1000).toISOString().slice(0, 19).replace('T', ' ')} UTC`;
}

/** A position, `58.250798° N, 11.450549° E`. */
export function fmtLatLon(lat, lon) {
  if (!Number.isFinite(lat) || !Number.isFinite(lon)) return '–';
  return `${Math.abs(lat).toFixed(6)}° ${lat >= 0 ? 'N' : 'S'}, ${Math.abs(lon).toFixed(6)}° ${lon >= 0 ? 'E' : 'W'}`;
}

/** The maps' common shift since the previous visit, `0.45 m (0.40 m north, -0.20 m east)`. */
export function shiftText(shift) {
  const [n, e] = Array.isArray(shift) ? shift : [NaN, NaN];
  if (!Number.isFinite(n) || !Number.isFinite(e)) return '–';
  return `${Math.hypot(n, e).toFixed(2)} m (${n.toFixed(2)} m north, ${e.toFixed(2)} m east)`;
}

/** How many buoys moved, were removed or are new since the previous visit. */
export function changeCounts(report) {
  const changes = report.buoys?.since_previous ?? [];
  return {
    moved: changes.filter((c) => c.status === 'seen' && c.moved).length,
    removed: changes.filter((c) => c.status === 'removed').length,
    new: changes.filter((c) => c.status === 'new').length,
  };
}

/** The report's headline figures, in order: `{key, label, value}`. */
export function summaryFigures(report) {
  const buoys = report.buoys ?? {};
  const prior = (buoys.found ?? 0) + (buoys.missing ?? 0);
  const previous = report.previous_visit;
  const counts = changeCounts(report);
  const sincePrevious = (n) => (previous ? String(n) : 'no previous visit');
  return [
    { key: 'lines', label: 'Lines inspected', value: `${report.lines_inspected} of ${report.lines?.length ?? 0}` },
    { key: 'uncovered', label: 'Uncovered, all sides', value: metres(report.uncovered_m) },
    { key: 'buoys-found', label: 'Prior buoys found', value: `${buoys.found ?? 0} of ${prior}` },
    { key: 'buoys-missing', label: 'Prior buoys missing', value: String(buoys.missing ?? 0) },
    { key: 'moved', label: 'Buoys moved since the previous visit', value: sincePrevious(counts.moved) },
    { key: 'removed', label: 'Buoys removed since the previous visit', value: sincePrevious(counts.removed) },
    { key: 'new', label: 'Buoys new since the previous visit', value: sincePrevious(counts.new) },
    { key: 'shift', label: 'Maps\u2019 common shift since the previous visit', value: previous ? shiftText(buoys.shift_since_previous_m) : 'no previous visit' },
  ];
}

/** One row per line and side: share inspected and seen, the uncovered stretches, the vehicles. */
export function sideRows(report) {
  return (report.lines ?? []).flatMap((line) => SIDES.map((side) => {
    const s = line.sides?.find((x) => x.side === side);
    if (!s) return { line: line.line, side, inspected: '–', seen: '–', uncovered: ['not passed'], vehicles: 'none', passed: false };
    return {
      line: line.line,
      side,
      inspected: pct(s.inspected_share),
      seen: pct(s.seen_share),
      uncovered: s.uncovered_m.length ? s.uncovered_m.map(stretch) : ['none'],
      vehicles: s.vehicles.length ? s.vehicles.join(', ') : 'none',
      passed: s.passed,
    };
  }));
}

/** One row per line: its length, whether inspected, the rope's bow, sag and stretches not seen. */
export function lineRows(report) {
  return (report.lines ?? []).map((line) => ({
    line: line.line,
    length: metres(line.length_m),
    inspected: line.inspected ? 'yes' : 'no',
    bow: Number.isFinite(line.bow_m) ? metres(line.bow_m, 2) : 'not measured',
    sagging: line.sagging ? 'yes' : 'no',
    ropeNotSeen: line.rope_not_seen_m.length ? line.rope_not_seen_m.map(stretch) : ['none'],
  }));
}

/** The buoys that changed since the previous visit: moved, removed, new. */
export function buoyChangeRows(report) {
  const changes = report.buoys?.since_previous ?? [];
  const order = { moved: 0, removed: 1, new: 2 };
  return changes
    .filter((c) => c.status !== 'seen' || c.moved)
    .map((c) => {
      if (c.status === 'seen') {
        return { status: 'moved', buoy: String(c.buoy), previous: String(c.previous_buoy), text: `moved by ${c.moved_m.toFixed(2)} ± ${c.moved_std_m.toFixed(2)} m` };
      }
      if (c.status === 'removed') {
        return { status: 'removed', buoy: '–', previous: String(c.previous_buoy), text: `removed (was ${c.north_m.toFixed(1)} m north, ${c.east_m.toFixed(1)} m east of the centre)` };
      }
      return { status: 'new', buoy: String(c.buoy), previous: '–', text: 'new' };
    })
    .sort((a, b) => order[a.status] - order[b.status]);
}

/** The prior's buoys the visit did not find, by line and index. */
export function missingPriorRows(report) {
  return (report.buoys?.prior ?? [])
    .filter((f) => f.found === null || f.found === undefined)
    .map((f) => ({ line: f.line, index: f.index, where: `${f.prior_north_m.toFixed(1)} m north, ${f.prior_east_m.toFixed(1)} m east of the centre` }));
}

/** Each vehicle's part: its plan revisions and, if the run gave it up, why. */
export function vehicleRows(report) {
  return (report.vehicles ?? []).map((v) => ({
    id: v.vehicle_id,
    from: fmtDateTime(v.from_unix_s),
    to: fmtDateTime(v.to_unix_s),
    lost: v.lost ?? null,
    plans: v.plans.map((p) => ({
      plan_id: p.plan_id,
      revision: String(p.revision),
      accepted: fmtDateTime(p.accepted_unix_s),
      issued_by: p.issued_by || '–',
      lines: p.lines.length ? p.lines.join(', ') : 'none',
    })),
  }));
}

/** What the page says when the report cannot be had. */
export function errorText(status, error) {
  if (status === 404) return `No such visit: ${error}.`;
  if (status === 0) return 'The gateway cannot be reached.';
  return `The report cannot be shown (HTTP ${status}): ${error}.`;
}

/** One entry of the Reports list, after its id: `completed, 2 of 2 lines, 0.0 m uncovered, ...`. */
export function summaryLine(s) {
  const parts = [
    s.state,
    fmtDateTime(s.made_unix_s),
    `${s.lines_inspected} of ${s.lines} lines inspected`,
    `${metres(s.uncovered_m)} uncovered`,
    `buoys ${s.buoys_found} found, ${s.buoys_missing} missing`,
  ];
  if (s.previous_visit) parts.push(`${s.buoys_moved} moved, ${s.buoys_removed} removed since ${s.previous_visit}`);
  if (s.vehicles?.length) parts.push(s.vehicles.join(', '));
  return parts.join('; ');
}

// Map styles. Colours keep 3:1 contrast on the light grid; the marks also differ in shape
// (filled, ringed, hollow, dashed), so a grey print tells them apart.
const GREEN = '#1c6b2c';
const ORANGE = '#a35a00';
const BLUE = '#1f5fa8';
const RED = '#a4161a';
const PURPLE = '#7b3fa0';
const INK = '#1b1f23';
const AMBER = '#c2410c';

/** A GeoJSON feature's map mark: `{shape: 'circle'|'line', className, ...Leaflet path options}`. */
export function featureStyle(p) {
  switch (p.kind) {
    case 'buoy':
      switch (p.status) {
        case 'moved': return { shape: 'circle', className: 'report-buoy report-buoy-moved', radius: 7, color: INK, weight: 3, fillColor: ORANGE, fillOpacity: 1 };
        case 'new': return { shape: 'circle', className: 'report-buoy report-buoy-new', radius: 6, color: BLUE, weight: 3, fillColor: '#ffffff', fillOpacity: 1 };
        case 'removed': return { shape: 'circle', className: 'report-buoy report-buoy-removed', radius: 7, color: RED, weight: 3, dashArray: '3 3', fillOpacity: 0 };
        default: return { shape: 'circle', className: 'report-buoy report-buoy-seen', radius: 5, color: INK, weight: 1, fillColor: GREEN, fillOpacity: 1 };
      }
    case 'prior_buoy':
      return { shape: 'circle', className: 'report-prior-missing', radius: 8, color: PURPLE, weight: 3, dashArray: '2 4', fillOpacity: 0 };
    case 'line':
      return { shape: 'line', className: 'report-line', color: INK, weight: 2, opacity: 1 };
    case 'uncovered':
      return { shape: 'line', className: 'report-uncovered', color: AMBER, weight: 9, opacity: 0.7, lineCap: 'butt' };
    case 'rope_not_seen':
      return { shape: 'line', className: 'report-rope-not-seen', color: RED, weight: 4, opacity: 1, dashArray: '8 5', lineCap: 'butt' };
    default:
      return { shape: 'line', className: 'report-other', color: INK, weight: 1, opacity: 1 };
  }
}

/** What the legend lists, each with the properties of a feature it stands for. */
export const LEGEND = [
  { label: 'Buoy seen, in place', properties: { kind: 'buoy', status: 'seen' } },
  { label: 'Buoy moved since the previous visit', properties: { kind: 'buoy', status: 'moved' } },
  { label: 'Buoy new since the previous visit', properties: { kind: 'buoy', status: 'new' } },
  { label: 'Buoy removed since the previous visit (where it was)', properties: { kind: 'buoy', status: 'removed' } },
  { label: 'Prior buoy not found', properties: { kind: 'prior_buoy', status: 'missing' } },
  { label: 'Line', properties: { kind: 'line' } },
  { label: 'Uncovered stretch (a side not inspected)', properties: { kind: 'uncovered' } },
  { label: 'Rope not seen from either side', properties: { kind: 'rope_not_seen' } },
];

/** Drawing order: stretches over lines, buoys on top. */
const Z = { line: 0, uncovered: 1, rope_not_seen: 2, prior_buoy: 3, buoy: 4 };

/** The features in the order they are drawn. */
export function drawOrder(features) {
  return [...features].sort((a, b) => (Z[a.properties?.kind] ?? -1) - (Z[b.properties?.kind] ?? -1));
}

/** A feature's tooltip. */
export function featureLabel(p) {
  switch (p.kind) {
    case 'buoy':
      if (p.status === 'removed') return `Buoy ${p.previous_buoy} of the previous visit: removed`;
      if (p.status === 'moved') return `Buoy ${p.buoy}: moved by ${p.moved_m.toFixed(2)} ± ${p.moved_std_m.toFixed(2)} m (${p.detections} detections)`;
      if (p.status === 'new') return `Buoy ${p.buoy}: new (${p.detections} detections)`;
      return `Buoy ${p.buoy}: ${p.detections} detections${p.vehicles?.length ? ` by ${p.vehicles.join(', ')}` : ''}`;
    case 'prior_buoy':
      return `Prior buoy ${p.index} of line ${p.line}: not found`;
    case 'line':
      return `Line ${p.line}: port ${pct(p.port_share)}, starboard ${pct(p.starboard_share)} inspected${p.sagging ? ', sagging' : ''}`;
    case 'uncovered':
      return `Line ${p.line} ${p.side}: uncovered ${stretch([p.from_m, p.to_m])}`;
    case 'rope_not_seen':
      return `Line ${p.line}: rope not seen ${stretch([p.from_m, p.to_m])}`;
    default:
      return '';
  }
}
