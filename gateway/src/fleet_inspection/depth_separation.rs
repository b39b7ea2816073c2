//! Depth separation on the way in and out: vehicles of a fleet inspection whose ways to the
//! farm or home cross are given different transit depths (`InspectionPlan::transit_depth_m`),
//! so they pass over and under each other where their paths cross. Inside the farm the
//! corridors and holds of `farm::allocation` keep them apart; this is for the water outside.
//!
//! # The ways, as the on-board inspection flies them
//! - In: from home (where the vehicle is now: it takes its fix there and leaves from it) in a
//!   straight line to the fix by the farm, on the line of the circuit's first leg before its
//!   first corner (the inspection's `farm_fix_point`). Every vehicle flies the whole farm's
//!   circuit, so every vehicle's way in ends at about the same point: in a fleet, all of them
//!   cross.
//! - Out: from the end of its last pass (both sides of each line, swept across the farm from
//!   the end nearest the circuit's start, as `Pass::sweep` and the inspection's ordering do)
//!   in a straight line home.
//!
//! Any two ways of two vehicles (in and in, out and out, one's in and another's out) that
//! intersect or pass within [`CLEARANCE_M`] make the two vehicles cross, whenever each flies
//! it: simple, and conservative (a vehicle held back may transit while another goes home).
//! The crossing vehicles are coloured greedily in the fleet's order, each given the shallowest
//! level no vehicle it crosses has: [`FIRST_TRANSIT_DEPTH_M`], then a [`TRANSIT_DEPTH_STEP_M`]
//! deeper each, never deeper than [`MAX_TRANSIT_DEPTH_M`]. Vehicles that cross nothing keep no
//! transit depth (the vehicle's own, its 1 m survey depth).
//!
//! # Why deeper transit is safe there
//! The ropes lie 1-2 m deep and are crossed only inside the farm; the ways in and out are
//! outside it. The vehicle flies its transit depth only outside the circuit round the farm
//! (12 m beyond the outer lines and the lines' ends), the survey depth inside it, so its dive
//! and climb stay clear of the ropes. A mooring leg running down from a line's end at 45
//! degrees (the simulator's) is 14 m deep or more outside the circuit, below the deepest level;
//! a farm moored with a shallower leg would need a shallower limit. The seabed of the farms
//! Kelpie is tried on is 15-20 m deep. The farm fix itself is taken at the surface, where depth
//! separates nothing; there the holds are what keeps vehicles apart.
//!
//! Pure: segments in the farm's frame (metres north, east), no I/O.

use protocol::farm_layout::{fix_before_corner, PriorLine};
use protocol::InspectionGeometry;
use thiserror::Error;

use crate::farm::{Allocation, FleetVehicle};

/// Two ways this close, or crossing, make their vehicles cross, m: SAM is 1.5 m long and its
/// navigation a metre or two off after a transit by dead reckoning.
pub const CLEARANCE_M: f64 = 5.0;
/// The shallowest transit level, m: a metre below the 1 m survey depth at which vehicles fly
/// the circuit round the farm (and transit without a transit depth).
pub const FIRST_TRANSIT_DEPTH_M: f64 = 2.0;
/// Between two levels, m: the depth controller holds its set-point to a few decimetres.
pub const TRANSIT_DEPTH_STEP_M: f64 = 1.0;
/// The deepest transit level, m (7 levels from 2 m): see the module doc for why it is safe.
pub const MAX_TRANSIT_DEPTH_M: f64 = 8.0;

/// A straight stretch of a vehicle's way, (north, east) m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub from: [f64; 2],
    pub to: [f64; 2],
}

/// A vehicle's way in and way out.
#[derive(Debug, Clone, PartialEq)]
pub struct Ways {
    pub vehicle_id: String,
    pub way_in: Segment,
    pub way_out: Segment,
}

/// Why the crossing vehicles cannot all be separated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SeparationError {
    #[error(
        "vehicle {vehicle_id:?}'s way in or out crosses vehicles at every transit depth from \
         {FIRST_TRANSIT_DEPTH_M} to {MAX_TRANSIT_DEPTH_M} m; offer fewer vehicles"
    )]
    NoLevelLeft { vehicle_id: String },
}

/// The transit depth of each vehicle of `allocation`, in its order: `Some` for those whose
/// ways cross another's. `offers` gives where each is (home); `lines` the prior's layout.
pub fn separate(
    lines: &[PriorLine],
    standoff_m: f64,
    offers: &[FleetVehicle],
    allocation: &Allocation,
) -> Result<Vec<(String, Option<f64>)>, SeparationError> {
    let ways: Vec<Ways> = allocation
        .shares
        .iter()
        .filter_map(|share| {
            let home = offers.iter().find(|o| o.vehicle_id == share.vehicle_id)?;
            let (way_in, way_out) = ways_of(
                lines,
                standoff_m,
                [home.north_m, home.east_m],
                &share.lines,
                &home.inspection,
            );
            Some(Ways {
                vehicle_id: share.vehicle_id.clone(),
                way_in,
                way_out,
            })
        })
        .collect();
    let depths = assign(&ways, CLEARANCE_M)?;
    Ok(ways.into_iter().map(|w| w.vehicle_id).zip(depths).collect())
}

/// Transit depths for `ways` (same order): vehicles whose ways come within `clearance_m` of
/// another vehicle's are coloured greedily, the rest get `None`.
pub fn assign(ways: &[Ways], clearance_m: f64) -> Result<Vec<Option<f64>>, SeparationError> {
    let n = ways.len();
    let crosses = |a: &Ways, b: &Ways| {
        [a.way_in, a.way_out].iter().any(|sa| {
            [b.way_in, b.way_out]
                .iter()
                .any(|sb| segment_distance_m(sa, sb) <= clearance_m)
        })
    };
    let neighbours: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| j != i && crosses(&ways[i], &ways[j]))
                .collect()
        })
        .collect();
    let mut levels: Vec<Option<usize>> = vec![None; n];
    for i in 0..n {
        if neighbours[i].is_empty() {
            continue;
        }
        let taken: Vec<usize> = neighbours[i].iter().filter_map(|&j| levels[j]).collect();
        let level = (0..).find(|l| !taken.contains(l)).unwrap_or(0);
        if level_depth_m(level) > MAX_TRANSIT_DEPTH_M + 1e-9 {
            return Err(SeparationError::NoLevelLeft {
                vehicle_id: ways[i].vehicle_id.clone(),
            });
        }
        levels[i] = Some(level);
    }
    Ok(levels.into_iter().map(|l| l.map(level_depth_m)).collect())
}

/// The depth of transit level `level` (0 the shallowest), m.
fn level_depth_m(level: usize) -> f64 {
    FIRST_TRANSIT_DEPTH_M + TRANSIT_DEPTH_STEP_M * level as f64
}

/// The way in and out of a vehicle at `home` flying `share` of `lines` (layout order, port to
/// starboard) at `standoff_m`, as the on-board inspection flies them (see the module doc).
pub fn ways_of(
    lines: &[PriorLine],
    standoff_m: f64,
    home: [f64; 2],
    share: &[usize],
    inspection: &InspectionGeometry,
) -> (Segment, Segment) {
    let Some(first) = lines.first() else {
        let stay = Segment {
            from: home,
            to: home,
        };
        return (stay, stay);
    };
    let (start, end) = (ne(first.start_ne_m), ne(first.end_ne_m));
    let along = unit(start, end).unwrap_or([1.0, 0.0]);
    // To starboard of the lines' direction.
    let across = [-along[1], along[0]];
    let at = |p: [f64; 2], a: f64, x: f64| {
        [
            p[0] + a * along[0] + x * across[0],
            p[1] + a * along[1] + x * across[1],
        ]
    };
    // The circuit starts (and ends) at the corner before line 0's start, outside it to port.
    let margin = inspection.survey_margin_m;
    let corner = at(start, -margin, -margin);
    let fix = fix_before_corner(
        home,
        corner,
        [-along[0], -along[1]],
        inspection.calibration_leg_m,
        inspection.farm_fix_run_m,
    );
    let way_in = Segment {
        from: home,
        to: fix,
    };
    let lo = share.iter().copied().filter(|&l| l < lines.len()).min();
    let hi = share.iter().copied().filter(|&l| l < lines.len()).max();
    let (Some(lo), Some(hi)) = (lo, hi) else {
        return (
            way_in,
            Segment {
                from: corner,
                to: home,
            },
        );
    };
    let track_end = |line: usize, at_start: bool, starboard: bool| {
        let l = &lines[line];
        let p = ne(if at_start { l.start_ne_m } else { l.end_ne_m });
        at(p, 0.0, if starboard { standoff_m } else { -standoff_m })
    };
    // The sweep whose first track starts nearest the circuit's end (ties: the first listed);
    // each line's second side comes back to the end its first began at.
    let mut best: Option<(f64, [f64; 2])> = None;
    for (ascending, forward) in [(true, true), (true, false), (false, true), (false, false)] {
        let (first_line, last_line) = if ascending { (lo, hi) } else { (hi, lo) };
        let begin = track_end(first_line, forward, !ascending);
        let d = dist(begin, corner);
        if best.as_ref().is_none_or(|(b, _)| d < *b - 1e-6) {
            best = Some((d, track_end(last_line, forward, ascending)));
        }
    }
    let last_end = best.map_or(corner, |(_, p)| p);
    (
        way_in,
        Segment {
            from: last_end,
            to: home,
        },
    )
}

/// The shortest distance between two segments, m; 0 when they cross.
pub fn segment_distance_m(a: &Segment, b: &Segment) -> f64 {
    if segments_cross(a, b) {
        return 0.0;
    }
    [
        point_segment_m(a.from, b),
        point_segment_m(a.to, b),
        point_segment_m(b.from, a),
        point_segment_m(b.to, a),
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min)
}

/// Whether the segments properly cross (touching and overlapping are found by the distances).
fn segments_cross(a: &Segment, b: &Segment) -> bool {
    let side = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let d1 = side(b.from, b.to, a.from);
    let d2 = side(b.from, b.to, a.to);
    let d3 = side(a.from, a.to, b.from);
    let d4 = side(a.from, a.to, b.to);
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

fn point_segment_m(p: [f64; 2], s: &Segment) -> f64 {
    let d = [s.to[0] - s.from[0], s.to[1] - s.from[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (((p[0] - s.from[0]) * d[0] + (p[1] - s.from[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, [s.from[0] + t * d[0], s.from[1] + t * d[1]])
}

fn ne(p: (f64, f64)) -> [f64; 2] {
    [p.0, p.1]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn unit(from: [f64; 2], to: [f64; 2]) -> Option<[f64; 2]> {
    let d = dist(from, to);
    (d > 1e-9).then(|| [(to[0] - from[0]) / d, (to[1] - from[1]) / d])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(from: [f64; 2], to: [f64; 2]) -> Segment {
        Segment { from, to }
    }

    /// A vehicle whose way in is `way_in` and whose way out goes nowhere near anything.
    fn ways(id: &str, way_in: Segment, away: f64) -> Ways {
        Ways {
            vehicle_id: id.into(),
            way_in,
            way_out: seg([away, 1000.0], [away + 1.0, 1000.0]),
        }
    }

    #[test]
    fn distances_between_segments() {
        let a = seg([0.0, 0.0], [10.0, 10.0]);
        assert_eq!(segment_distance_m(&a, &seg([0.0, 10.0], [10.0, 0.0])), 0.0);
        let d = segment_distance_m(&a, &seg([0.0, 3.0], [-10.0, 3.0]));
        assert!((d - 3.0 / 2f64.sqrt()).abs() < 1e-9, "{d}");
        let parallel =
            segment_distance_m(&seg([0.0, 0.0], [10.0, 0.0]), &seg([0.0, 7.0], [10.0, 7.0]));
        assert!((parallel - 7.0).abs() < 1e-9, "{parallel}");
        // A point (zero-length way) on another segment.
        assert_eq!(
            segment_distance_m(&seg([5.0, 0.0], [5.0, 0.0]), &seg([0.0, 0.0], [10.0, 0.0])),
            0.0
        );
    }

    #[test]
    fn crossing_ways_get_distinct_depths_at_least_a_metre_apart() {
        let fleet = [
            ways("a", seg([0.0, 0.0], [100.0, 100.0]), 0.0),
            ways("b", seg([0.0, 100.0], [100.0, 0.0]), 500.0),
        ];
        let depths = assign(&fleet, CLEARANCE_M).expect("separated");
        let (Some(a), Some(b)) = (depths[0], depths[1]) else {
            panic!("both separated: {depths:?}");
        };
        assert!((a - b).abs() >= 1.0, "{depths:?}");
        assert!(
            a >= FIRST_TRANSIT_DEPTH_M && b <= MAX_TRANSIT_DEPTH_M,
            "{depths:?}"
        );
    }

    #[test]
    fn ways_that_cross_nothing_get_no_transit_depth() {
        let fleet = [
            ways("a", seg([0.0, 0.0], [100.0, 0.0]), 0.0),
            ways("b", seg([0.0, 20.0], [100.0, 20.0]), 500.0),
        ];
        assert_eq!(assign(&fleet, CLEARANCE_M), Ok(vec![None, None]));
        // Within the clearance counts as crossing: 4 m apart.
        let near = [
            ways("a", seg([0.0, 0.0], [100.0, 0.0]), 0.0),
            ways("b", seg([0.0, 4.0], [100.0, 4.0]), 500.0),
        ];
        let depths = assign(&near, CLEARANCE_M).expect("separated");
        assert!(depths.iter().all(Option::is_some), "{depths:?}");
    }

    #[test]
    fn one_way_in_crossing_anothers_way_out_separates_them() {
        let a = Ways {
            vehicle_id: "a".into(),
            way_in: seg([0.0, 0.0], [1.0, 0.0]),
            way_out: seg([50.0, -50.0], [50.0, 50.0]),
        };
        let b = ways("b", seg([0.0, 10.0], [100.0, 10.0]), 500.0);
        let depths = assign(&[a, b], CLEARANCE_M).expect("separated");
        assert_eq!(depths, vec![Some(2.0), Some(3.0)]);
    }

    #[test]
    fn three_mutually_crossing_ways_get_three_depths_and_a_bystander_none() {
        let fleet = [
            ways("a", seg([0.0, -50.0], [0.0, 50.0]), 0.0),
            ways("b", seg([-50.0, -50.0], [50.0, 50.0]), 300.0),
            ways("c", seg([-50.0, 50.0], [50.0, -50.0]), 600.0),
            ways("d", seg([500.0, 500.0], [600.0, 500.0]), 900.0),
        ];
        let depths = assign(&fleet, CLEARANCE_M).expect("separated");
        assert_eq!(depths, vec![Some(2.0), Some(3.0), Some(4.0), None]);
    }

    #[test]
    fn more_crossing_vehicles_than_levels_is_refused_naming_the_first_left_over() {
        let levels =
            ((MAX_TRANSIT_DEPTH_M - FIRST_TRANSIT_DEPTH_M) / TRANSIT_DEPTH_STEP_M) as usize + 1;
        // Every way in ends at one point: all cross.
        let fleet: Vec<Ways> = (0..=levels)
            .map(|k| {
                ways(
                    &format!("v{k}"),
                    seg([-100.0, 20.0 * k as f64], [0.0, 0.0]),
                    200.0 * k as f64,
                )
            })
            .collect();
        let err = assign(&fleet, CLEARANCE_M).expect_err("one level short");
        assert_eq!(
            err,
            SeparationError::NoLevelLeft {
                vehicle_id: format!("v{levels}")
            }
        );
        let depths = assign(&fleet[..levels], CLEARANCE_M).expect("just enough");
        assert_eq!(depths.last(), Some(&Some(MAX_TRANSIT_DEPTH_M)));
    }

    /// The ways are the vehicle's: in to the fix before the circuit's first corner, out from
    /// the end of its share's last pass.
    #[test]
    fn the_ways_run_to_the_farm_fix_and_home_from_the_last_pass() {
        // Three lines running north, 100 m long, 10 m apart, starting at north 0.
        let lines: Vec<PriorLine> = (0..3)
            .map(|i| PriorLine {
                index: i,
                start_ne_m: (0.0, 10.0 * i as f64),
                end_ne_m: (100.0, 10.0 * i as f64),
                buoys_ne_m: Vec::new(),
            })
            .collect();
        let home = [-200.0, 100.0];
        let (way_in, way_out) = ways_of(&lines, 3.0, home, &[1, 2], &InspectionGeometry::SAM);
        assert_eq!(way_in.from, home);
        // 30 m south of the corner at (-12, -12).
        let fix = way_in.to;
        assert!(
            (fix[0] - -42.0).abs() < 1e-9 && (fix[1] - -12.0).abs() < 1e-9,
            "{fix:?}"
        );
        // Line 1's port side north, back on its starboard, line 2 likewise: ends at line 2's
        // start on its starboard side.
        let end = way_out.from;
        assert!(
            (end[0] - 0.0).abs() < 1e-9 && (end[1] - 23.0).abs() < 1e-9,
            "{end:?}"
        );
        assert_eq!(way_out.to, home);

        // A vehicle tuned to circle 20 m out and fix 50 m before the corner says so in its
        // profile, and its way in ends where it will fix.
        let wide = InspectionGeometry {
            survey_margin_m: 20.0,
            calibration_leg_m: 40.0,
            farm_fix_run_m: 50.0,
        };
        let (way_in, _) = ways_of(&lines, 3.0, home, &[1, 2], &wide);
        let fix = way_in.to;
        assert!(
            (fix[0] - -70.0).abs() < 1e-9 && (fix[1] - -20.0).abs() < 1e-9,
            "{fix:?}"
        );
    }
}
