// Each vehicle's own colour, used everywhere it appears (marker, track, plan, map), given in the
// order vehicles are first seen. The colours keep 3:1 contrast on the page's light map.

const PALETTE = ['#1f5fa8', '#b8321a', '#2a7d2e', '#7b3fa0', '#a35a00', '#0f7c86', '#a3296b', '#5b5b5b'];
const assigned = new Map();

/** The colour of vehicle `id`. */
export function vehicleColor(id) {
  if (!assigned.has(id)) assigned.set(id, PALETTE[assigned.size % PALETTE.length]);
  return assigned.get(id);
}
