// Geodesy for the page: the vehicles' local frame (metres north and east of an origin, the same
// WGS-84 tangent plane as the vehicle's protocol::geo), in which plans are measured as the vehicle
// measures them, and great-circle distance and bearing (Turf) for the measure tool. Pure functions.
import { distance } from '@turf/distance';
import { bearing } from '@turf/bearing';
import { destination } from '@turf/destination';

/** WGS-84 semi-major axis, m (protocol::geo). */
const WGS84_A_M = 6378137.0;
/** WGS-84 first eccentricity squared (protocol::geo). */
const WGS84_E2 = 6.69437999014e-3;
const DEG = Math.PI / 180;

/** Metres per radian of latitude and of longitude at an origin latitude, degrees. */
function radiiM(originLat) {
  const s = Math.sin(originLat * DEG);
  const w = Math.sqrt(1 - WGS84_E2 * s * s);
  return { meridional: (WGS84_A_M * (1 - WGS84_E2)) / (w * w * w), parallel: (WGS84_A_M / w) * Math.cos(originLat * DEG) };
}

/** Local (north_m, east_m) of a position, from the frame anchored at `origin` ({lat, lon}). */
export function toLocal(origin, lat, lon) {
  const r = radiiM(origin.lat);
  return { north_m: (lat - origin.lat) * DEG * r.meridional, east_m: (lon - origin.lon) * DEG * r.parallel };
}

/** WGS-84 {lat, lon} of a local (north_m, east_m) in the frame anchored at `origin`. */
export function toGeo(origin, north_m, east_m) {
  const r = radiiM(origin.lat);
  return { lat: origin.lat + north_m / r.meridional / DEG, lon: origin.lon + east_m / r.parallel / DEG };
}

/**
 * The origin of the frame in which a point at (lat, lon) lies at (north_m, east_m): inverts the
 * tangent plane (two fixed-point rounds are exact to well under a millimetre over a farm).
 */
export function originFrom(lat, lon, north_m, east_m) {
  let origin = { lat, lon };
  for (let i = 0; i < 3; i += 1) {
    const r = radiiM(origin.lat);
    origin = { lat: lat - north_m / r.meridional / DEG, lon: lon - east_m / r.parallel / DEG };
  }
  return origin;
}

/** Distance between two {lat, lon} in the tangent plane at `a`, as the vehicle measures legs, m. */
export function distanceM(a, b) {
  const { north_m, east_m } = toLocal(a, b.lat, b.lon);
  return Math.hypot(north_m, east_m);
}

/** Great-circle distance between two {lat, lon} (Turf, a spherical Earth), m. */
export function greatCircleM(a, b) {
  return distance([a.lon, a.lat], [b.lon, b.lat], { units: 'meters' });
}

/** Initial bearing from a to b, degrees clockwise from north, 0-360. */
export function bearingDeg(a, b) {
  return (bearing([a.lon, a.lat], [b.lon, b.lat]) + 360) % 360;
}

/** The point `distance_m` from `from` along `bearing_deg`. */
export function destinationPoint(from, distance_m, bearing_deg) {
  const [lon, lat] = destination([from.lon, from.lat], distance_m, bearing_deg, { units: 'meters' }).geometry.coordinates;
  return { lat, lon };
}

/** A position in decimal degrees for a person: `58.249721° N, 11.446240° E`. */
export function formatLatLon(lat, lon, digits = 6) {
  const ns = lat >= 0 ? 'N' : 'S';
  const ew = lon >= 0 ? 'E' : 'W';
  return `${Math.abs(lat).toFixed(digits)}° ${ns}, ${Math.abs(lon).toFixed(digits)}° ${ew}`;
}
