// A fleet inspection run as the gateway answers it (`GET /api/fleet-inspections/{id}`), in words
// for the panel. Pure.

/**
 * One line of text per vehicle of a run: its lines, stage, sides flown, the depth it keeps on its
 * ways in and out (set by the gateway where ways cross) and why it was given up.
 */
export function describeVehicles(run) {
  return (run.vehicles ?? []).map((v) => {
    const lines = v.assignments.flatMap((a) => a.lines);
    const stage = v.assignments.find((a) => a.stage !== 'completed' && a.stage !== 'ended')?.stage
      ?? v.assignments[v.assignments.length - 1]?.stage ?? 'none';
    const flown = Object.entries(v.done ?? {}).filter(([, sides]) => sides[0] && sides[1]).map(([l]) => Number(l));
    const lost = v.lost ? `, given up: ${v.lost}` : '';
    const depth = Number.isFinite(v.transit_depth_m) ? `; transit at ${v.transit_depth_m} m` : '';
    return { id: v.vehicle_id, text: `${v.vehicle_id}: lines ${lines.join(', ')}; ${stage}; flown ${flown.length ? flown.join(', ') : 'none'}${depth}${lost}` };
  });
}
