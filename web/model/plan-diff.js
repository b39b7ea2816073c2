// What changes between two waypoint plans: waypoints added, removed, moved and otherwise changed,
// found by aligning the two sequences (an edit distance), so no ids are needed. Pure.
import { distanceM } from './geo.js';

/** Two waypoints closer than this are at the same place, m. */
export const SAME_PLACE_M = 0.05;

const FIELDS = ['depth_m', 'speed_mps', 'sensors', 'hold'];

function changedFields(a, b) {
  return FIELDS.filter((f) => JSON.stringify(a[f] ?? null) !== JSON.stringify(b[f] ?? null));
}

/**
 * The change from plan `before` to plan `after`:
 * `{added: [{index}], removed: [{index}], moved: [{from, to, distance_m}], changed: [{index, fields}], same}`
 * with indices into `after` (added, moved.to, changed) and `before` (removed, moved.from).
 */
export function diffPlans(before, after) {
  const a = before?.waypoints ?? [];
  const b = after?.waypoints ?? [];
  // cost[i][j]: aligning a[i..] with b[j..]; a substitution is a move (1) or a same-place change (0.5).
  const subCost = (x, y) => {
    const moved = distanceM(x, y) > SAME_PLACE_M;
    if (moved) return 1;
    return changedFields(x, y).length ? 0.5 : 0;
  };
  const cost = Array.from({ length: a.length + 1 }, () => new Float64Array(b.length + 1));
  for (let i = a.length; i >= 0; i -= 1) {
    for (let j = b.length; j >= 0; j -= 1) {
      if (i === a.length) cost[i][j] = b.length - j;
      else if (j === b.length) cost[i][j] = a.length - i;
      else cost[i][j] = Math.min(subCost(a[i], b[j]) + cost[i + 1][j + 1], 1 + cost[i + 1][j], 1 + cost[i][j + 1]);
    }
  }
  const out = { added: [], removed: [], moved: [], changed: [] };
  let i = 0;
  let j = 0;
  while (i < a.length || j < b.length) {
    if (i < a.length && j < b.length && cost[i][j] === subCost(a[i], b[j]) + cost[i + 1][j + 1]) {
      const d = distanceM(a[i], b[j]);
      if (d > SAME_PLACE_M) out.moved.push({ from: i, to: j, distance_m: d });
      const fields = changedFields(a[i], b[j]);
      if (fields.length) out.changed.push({ index: j, fields });
      i += 1;
      j += 1;
    } else if (i < a.length && cost[i][j] === 1 + cost[i + 1][j]) {
      out.removed.push({ index: i });
      i += 1;
    } else {
      out.added.push({ index: j });
      j += 1;
    }
  }
  out.same = !out.added.length && !out.removed.length && !out.moved.length && !out.changed.length
    && before?.plan_id === after?.plan_id;
  return out;
}

/** The change in words, e.g. `1 added (#3), 1 moved (#2 by 12.0 m), depth of #1 changed`. */
export function describeDiff(diff) {
  const n = (i) => `#${i + 1}`;
  const parts = [];
  if (diff.added.length) parts.push(`${diff.added.length} added (${diff.added.map((x) => n(x.index)).join(', ')})`);
  if (diff.removed.length) parts.push(`${diff.removed.length} removed (${diff.removed.map((x) => n(x.index)).join(', ')} of the running plan)`);
  if (diff.moved.length) parts.push(`${diff.moved.length} moved (${diff.moved.map((x) => `${n(x.to)} by ${x.distance_m.toFixed(1)} m`).join(', ')})`);
  for (const c of diff.changed) parts.push(`${c.fields.join(', ')} of ${n(c.index)} changed`);
  return parts.length ? parts.join('; ') : 'no waypoint changes';
}
