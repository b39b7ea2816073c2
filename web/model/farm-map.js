// The farm as a vehicle mapped it, as shapes to draw: 2-sigma covariance ellipses of buoys, the
// band of a line's lateral uncertainty, and which estimated buoy each prior buoy became. Pure.
import { toLocal, toGeo, distanceM } from './geo.js';

const DEG = Math.PI / 180;
/** Ellipses and bands are drawn at this many sigmas. */
export const SIGMAS = 2;
/** A prior buoy is matched to the nearest estimate within this distance, m. */
export const MATCH_MAX_M = 15;

/**
 * The ellipse of a (north, east) covariance in m^2 at `sigmas`: semi-axes (major, minor) in m
 * and the major axis's direction, degrees clockwise from north.
 */
export function covarianceEllipse(cov, sigmas = SIGMAS) {
  const [[nn, ne], [, ee]] = cov;
  const mean = (nn + ee) / 2;
  const root = Math.sqrt(((nn - ee) / 2) ** 2 + ne * ne);
  const l1 = Math.max(mean + root, 0);
  const l2 = Math.max(mean - root, 0);
  // The eigenvector of l1 in (north, east); its angle from north towards east.
  const direction = Math.abs(ne) < 1e-15 && nn >= ee ? 0 : Math.atan2(l1 - nn, ne);
  const orientation_deg = ((direction / DEG) % 180 + 180) % 180;
  return { major_m: sigmas * Math.sqrt(l1), minor_m: sigmas * Math.sqrt(l2), orientation_deg };
}

/** The ellipse around `centre` ({lat, lon}) as a ring of {lat, lon}. */
export function ellipseRing(centre, ellipse, points = 36) {
  const t0 = ellipse.orientation_deg * DEG;
  const ring = [];
  for (let k = 0; k < points; k += 1) {
    const t = (2 * Math.PI * k) / points;
    const a = ellipse.major_m * Math.cos(t);
    const b = ellipse.minor_m * Math.sin(t);
    // Major axis along t0 (north toward east), minor axis 90 degrees clockwise of it.
    const n = a * Math.cos(t0) - b * Math.sin(t0);
    const e = a * Math.sin(t0) + b * Math.cos(t0);
    ring.push(toGeo(centre, n, e));
  }
  return ring;
}

/** The band `sigmas` lateral sigmas either side of a mapped line, as a ring of {lat, lon}. */
export function lineBand(line, sigmas = SIGMAS) {
  const start = { lat: line.start.lat, lon: line.start.lon };
  const end = toLocal(start, line.end.lat, line.end.lon);
  const h = Math.atan2(end.east_m, end.north_m);
  const w = sigmas * Math.max(line.lateral_std_m ?? 0, 0);
  const dn = -Math.sin(h) * w;
  const de = Math.cos(h) * w;
  return [
    toGeo(start, dn, de), toGeo(start, end.north_m + dn, end.east_m + de),
    toGeo(start, end.north_m - dn, end.east_m - de), toGeo(start, -dn, -de),
  ];
}

/**
 * Each prior buoy's estimate: the nearest estimated buoy within `maxM`, each estimate used once,
 * closest pairs first. Returns `[{prior, estimate, distance_m}]`.
 */
export function matchPriorBuoys(priorBuoys, estimates, maxM = MATCH_MAX_M) {
  const pairs = [];
  priorBuoys.forEach((p, i) => estimates.forEach((e, j) => {
    const d = distanceM(p, e);
    if (d <= maxM) pairs.push({ i, j, d });
  }));
  pairs.sort((x, y) => x.d - y.d);
  const usedP = new Set();
  const usedE = new Set();
  const out = [];
  for (const { i, j, d } of pairs) {
    if (usedP.has(i) || usedE.has(j)) continue;
    usedP.add(i);
    usedE.add(j);
    out.push({ prior: priorBuoys[i], estimate: estimates[j], distance_m: d });
  }
  return out;
}
