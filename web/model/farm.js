// The farm prior (the operator's belief about a farm, the subject of an inspection) and its
// geometry: from the first line's two end buoys, to lines and buoys, from imported GeoJSON. Pure.
import { toLocal, toGeo } from './geo.js';

const DEG = Math.PI / 180;

/** Defaults for the prior's counts and depths and the inspection's way of running. */
export const DEFAULT_FARM_FIELDS = Object.freeze({ lines: 2, spacing_m: 10, buoys_per_line: 3, rope_depth_m: 2, side: 'starboard' });
export const DEFAULT_INSPECTION = Object.freeze({ depth_m: 1, speed_mps: 1, standoff_m: 3 });

const round = (x, digits) => Math.round(x * 10 ** digits) / 10 ** digits;

/**
 * The prior from the first line's end buoys `a` (start) and `b` (end), {lat, lon}, and the fields:
 * lines, spacing_m, buoys_per_line, rope_depth_m, side (`starboard` or `port`: where the other
 * lines lie, looking from a to b).
 */
export function priorFromEndBuoys(a, b, fields) {
  const { north_m, east_m } = toLocal(a, b.lat, b.lon);
  const heading = Math.atan2(east_m, north_m);
  const length = Math.hypot(north_m, east_m);
  const sign = fields.side === 'port' ? -1 : 1;
  const offset = (sign * (fields.lines - 1) * fields.spacing_m) / 2;
  const centreN = north_m / 2 - Math.sin(heading) * offset;
  const centreE = east_m / 2 + Math.cos(heading) * offset;
  const centre = toGeo(a, centreN, centreE);
  return {
    center_lat: round(centre.lat, 7),
    center_lon: round(centre.lon, 7),
    heading_deg: round(((heading / DEG) + 360) % 360, 2),
    lines: fields.lines,
    line_length_m: round(length, 2),
    spacing_m: fields.spacing_m,
    buoys_per_line: fields.buoys_per_line,
    rope_depth_m: fields.rope_depth_m,
  };
}

/**
 * The prior's lines, ordered from port to starboard looking along its heading (as the vehicle
 * numbers them), each `{index, start, end, buoys}` in {lat, lon}, buoys evenly from start to end.
 */
export function priorGeometry(prior) {
  const centre = { lat: prior.center_lat, lon: prior.center_lon };
  const h = prior.heading_deg * DEG;
  const along = [Math.cos(h), Math.sin(h)];
  const across = [-Math.sin(h), Math.cos(h)];
  const half = prior.line_length_m / 2;
  const lines = [];
  for (let index = 0; index < prior.lines; index += 1) {
    const offset = (index - (prior.lines - 1) / 2) * prior.spacing_m;
    const mid = [offset * across[0], offset * across[1]];
    const start = [mid[0] - half * along[0], mid[1] - half * along[1]];
    const end = [mid[0] + half * along[0], mid[1] + half * along[1]];
    const gaps = Math.max(prior.buoys_per_line - 1, 1);
    const buoys = [];
    for (let k = 0; k < prior.buoys_per_line; k += 1) {
      const t = k / gaps;
      buoys.push(toGeo(centre, start[0] + t * (end[0] - start[0]), start[1] + t * (end[1] - start[1])));
    }
    lines.push({ index, start: toGeo(centre, ...start), end: toGeo(centre, ...end), buoys });
  }
  return lines;
}

/** The first line's end buoys of a prior, given where the other lines lie (the inverse of priorFromEndBuoys). */
export function endBuoysOfPrior(prior, side = 'starboard') {
  const lines = priorGeometry(prior);
  const first = side === 'port' ? lines[lines.length - 1] : lines[0];
  return { a: first.start, b: first.end };
}

/**
 * A prior from GeoJSON lines (LineStrings, first and last vertex the end buoys) and buoys (Points):
 * heading, length and spacing averaged, lines counted, buoys per line from the Points (else 2).
 * Returns `{prior, notes}` or throws an Error saying what is wrong.
 */
export function priorFromGeoJson(json, { rope_depth_m = DEFAULT_FARM_FIELDS.rope_depth_m } = {}) {
  const features = json?.type === 'FeatureCollection' ? json.features : null;
  if (!Array.isArray(features)) throw new Error('not a GeoJSON FeatureCollection');
  const lineStrings = features.filter((f) => f?.geometry?.type === 'LineString' && f.geometry.coordinates.length >= 2);
  const points = features.filter((f) => f?.geometry?.type === 'Point');
  if (!lineStrings.length) throw new Error('no farm lines (LineString features) in the file');
  const notes = [];
  const first = lineStrings[0].geometry.coordinates[0];
  const origin = { lat: first[1], lon: first[0] };
  const local = (c) => toLocal(origin, c[1], c[0]);
  const segs = lineStrings.map((f) => {
    const c = f.geometry.coordinates;
    return { s: local(c[0]), e: local(c[c.length - 1]), depth: f.properties?.rope_depth_m };
  });
  const h0 = Math.atan2(segs[0].e.east_m - segs[0].s.east_m, segs[0].e.north_m - segs[0].s.north_m);
  // Lines drawn the other way round are turned to run along the first.
  for (const seg of segs) {
    const h = Math.atan2(seg.e.east_m - seg.s.east_m, seg.e.north_m - seg.s.north_m);
    if (Math.cos(h - h0) < 0) [seg.s, seg.e] = [seg.e, seg.s];
  }
  let sx = 0;
  let sy = 0;
  for (const seg of segs) {
    const h = Math.atan2(seg.e.east_m - seg.s.east_m, seg.e.north_m - seg.s.north_m);
    sx += Math.cos(h);
    sy += Math.sin(h);
  }
  const heading = Math.atan2(sy, sx);
  const across = [-Math.sin(heading), Math.cos(heading)];
  const mids = segs.map((seg) => ({ n: (seg.s.north_m + seg.e.north_m) / 2, e: (seg.s.east_m + seg.e.east_m) / 2 }));
  const offsets = mids.map((m) => m.n * across[0] + m.e * across[1]).sort((x, y) => x - y);
  const spacing = offsets.length > 1 ? (offsets[offsets.length - 1] - offsets[0]) / (offsets.length - 1) : 10;
  const length = segs.reduce((sum, seg) => sum + Math.hypot(seg.e.north_m - seg.s.north_m, seg.e.east_m - seg.s.east_m), 0) / segs.length;
  const centreN = mids.reduce((s, m) => s + m.n, 0) / mids.length;
  const centreE = mids.reduce((s, m) => s + m.e, 0) / mids.length;
  const centre = toGeo(origin, centreN, centreE);
  let buoysPerLine = 2;
  if (points.length) buoysPerLine = Math.max(2, Math.round(points.length / segs.length));
  else notes.push('no buoys (Point features): 2 per line, one at each end');
  const depths = segs.map((s) => s.depth).filter(Number.isFinite);
  return {
    prior: {
      center_lat: round(centre.lat, 7),
      center_lon: round(centre.lon, 7),
      heading_deg: round(((heading / DEG) + 360) % 360, 2),
      lines: segs.length,
      line_length_m: round(length, 2),
      spacing_m: round(spacing, 2),
      buoys_per_line: buoysPerLine,
      rope_depth_m: depths.length ? depths[0] : rope_depth_m,
    },
    notes,
  };
}

/** The prior as GeoJSON lines and buoys (what priorFromGeoJson reads back). */
export function priorToGeoJson(prior) {
  const features = [];
  for (const line of priorGeometry(prior)) {
    features.push({
      type: 'Feature',
      geometry: { type: 'LineString', coordinates: [[line.start.lon, line.start.lat], [line.end.lon, line.end.lat]] },
      properties: { kind: 'line', index: line.index, rope_depth_m: prior.rope_depth_m },
    });
    line.buoys.forEach((b, k) => features.push({
      type: 'Feature', geometry: { type: 'Point', coordinates: [b.lon, b.lat] }, properties: { kind: 'buoy', line: line.index, index: k },
    }));
  }
  return { type: 'FeatureCollection', features };
}

/** The inspection as `PUT /api/vehicles/{id}/mission` takes it. */
export function inspectionJson(plan_id, prior, { depth_m, speed_mps, standoff_m }) {
  return { plan_id, inspection: { farm: { ...prior }, depth_m, speed_mps, standoff_m } };
}
