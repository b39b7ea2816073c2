// A vehicle's mission status in words (phase, line and side, leg), and whether the page's plan is
// the one the vehicle runs. Pure functions of the gateway's JSON.

/** Where the plan is: `leg 2`, `line 1, port side, 12 m along`, `survey`. */
export function describePoint(point) {
  if (!point) return '–';
  if (point.type === 'waypoint') return `leg ${point.leg} (to #${point.leg + 1}), ${Math.round(point.along_m ?? 0)} m along`;
  if (point.type === 'line') return `line ${point.line}, ${point.side} side, ${Math.round(point.along_m ?? 0)} m along`;
  if (point.type === 'phase') return point.name.replace(/_/g, ' ');
  return '–';
}

/** The inspection's phase name of a point (`gps_fix`, `transit`, `survey`, `line`, `return`, `surface`). */
export function phaseOf(point) {
  if (!point) return null;
  if (point.type === 'phase') return point.name;
  if (point.type === 'line') return 'line';
  return null;
}

/** A hash shortened for a person. */
export const shortHash = (hash) => (hash ? hash.slice(0, 8) : '–');

/**
 * Whether the page's plan is the vehicle's: `none` (no plan on the vehicle), `same` (the vehicle
 * runs exactly this plan), `differs`, or `unknown` (the page's hash could not be computed).
 */
export function syncState(pageHash, mission) {
  if (!mission || !mission.hash || mission.state === 'none') return 'none';
  if (!pageHash) return 'unknown';
  return pageHash === mission.hash ? 'same' : 'differs';
}

/** Whether a mission is under way (a replacement then needs the operator's confirmation). */
export const isUnderWay = (mission) => mission?.state === 'running' || mission?.state === 'paused';
