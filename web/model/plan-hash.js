// The vehicle's plan hash on the page: a plan's canonical JSON as the vehicle writes it (serde field
// order, floats always with a decimal point) and its SHA-256, so the page can tell whether the
// vehicle runs exactly the plan it shows. Pure; needs WebCrypto's subtle digest, else answers null.

/** Float fields of the plan's JSON; every other number is an integer count. */
const INTEGER_FIELDS = new Set(['lines', 'buoys_per_line']);

/** A float as serde_json (ryu) writes it: shortest round-trip digits, `.0` on whole numbers. */
export function floatText(x) {
  if (!Number.isFinite(x)) return 'null';
  if (Object.is(x, -0)) return '-0.0';
  const text = String(x);
  if (/^-?\d+$/.test(text)) return `${text}.0`;
  // JS writes 1e+21 where ryu writes 1e21; plan values never get there but keep the two alike.
  return text.replace('e+', 'e');
}

function value(v, key) {
  if (v === null || v === undefined) return 'null';
  if (typeof v === 'number') return INTEGER_FIELDS.has(key) ? String(Math.trunc(v)) : floatText(v);
  if (typeof v === 'string' || typeof v === 'boolean') return JSON.stringify(v);
  if (Array.isArray(v)) return `[${v.map((x) => value(x, key)).join(',')}]`;
  return object(v, Object.keys(v));
}

function object(o, keys) {
  return `{${keys.filter((k) => o[k] !== undefined).map((k) => `${JSON.stringify(k)}:${value(o[k], k)}`).join(',')}}`;
}

/** Field order of each message, as the vehicle's structs declare them. */
const ORDER = {
  waypoint: ['lat', 'lon', 'depth_m', 'speed_mps', 'sensors', 'hold'],
  hold: ['duration_s', 'radius_m'],
  inspection: ['farm', 'depth_m', 'speed_mps', 'standoff_m', 'lines', 'transit_depth_m'],
  farm: ['center_lat', 'center_lon', 'heading_deg', 'lines', 'line_length_m', 'spacing_m', 'buoys_per_line', 'rope_depth_m'],
};

/** Optional fields the vehicle leaves out when absent (serde `skip_serializing_if`). */
const SKIPPED_WHEN_NULL = new Set(['hold', 'duration_s', 'lines', 'transit_depth_m']);

function ordered(o, keys) {
  const out = {};
  for (const k of keys) {
    if (o[k] === undefined || (o[k] === null && SKIPPED_WHEN_NULL.has(k))) continue;
    out[k] = o[k];
  }
  return out;
}

/** The canonical JSON text of a mission plan (`{plan_id, waypoints}` or `{plan_id, inspection}`). */
export function canonicalPlanJson(plan) {
  const parts = [`"plan_id":${JSON.stringify(String(plan.plan_id))}`];
  if (Array.isArray(plan.waypoints)) {
    const waypoints = plan.waypoints.map((w) => {
      const o = ordered(w, ORDER.waypoint);
      if (o.hold) o.hold = ordered(o.hold, ORDER.hold);
      return object(o, Object.keys(o));
    });
    parts.push(`"waypoints":[${waypoints.join(',')}]`);
  } else if (plan.inspection) {
    const i = ordered(plan.inspection, ORDER.inspection);
    i.farm = ordered(i.farm, ORDER.farm);
    parts.push(`"inspection":${object(i, Object.keys(i))}`);
  }
  return `{${parts.join(',')}}`;
}

/** SHA-256 (hex) of the plan's canonical JSON, as the vehicle reports it; null without WebCrypto. */
export async function planHash(plan) {
  const subtle = globalThis.crypto?.subtle;
  if (!subtle) return null;
  const digest = await subtle.digest('SHA-256', new TextEncoder().encode(canonicalPlanJson(plan)));
  return [...new Uint8Array(digest)].map((b) => b.toString(16).padStart(2, '0')).join('');
}
