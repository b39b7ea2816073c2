//! What a visit saw of each line: per side, the share inspected and each uncovered stretch, from
//! what every vehicle's sidescan saw ([`SideCoverage`] in its farm maps); per line, stretches
//! where neither side saw the rope (a broken or sunken rope) and how far the rope bowed from
//! straight (sag). Pure, over the vehicles' maps.

use protocol::{FarmMap, Side, SideCoverage};
use serde::{Deserialize, Serialize};

/// The first and last metres of a line are not judged: a vehicle's line model has the line's ends
/// from the circuit's map to a metre or two (on the simulator the models run about a metre past
/// the end buoys), so its first and last metre may not be rope at all.
pub const END_MARGIN_M: f64 = 2.0;
/// A gap shorter than this between stretches where the rope was seen at the standoff is closed:
/// the vehicle held the rope's offset path through it, the rope cannot leave the band in so short
/// a distance (a bow of metres over 200 m moves it centimetres), and the sonar pinged it some
/// fifty times there; only the detector missed. On the simulator, where the truth says every
/// metre was passed at the standoff, the detector leaves gaps of 0.5-3.5 m, the longest a few
/// metres from the lines' end buoys. A longer gap is listed. So is a gap as short at either end
/// of the judged span.
pub const BRIDGE_M: f64 = 5.0;
/// Uncovered stretches shorter than this are not listed, m (as the simulator's scoring).
pub const MIN_UNCOVERED_M: f64 = 1.0;
/// A stretch this long where neither side saw the rope is reported as the rope missing there, m.
pub const ROPE_NOT_SEEN_MIN_M: f64 = 5.0;
/// A rope bowed farther than this from straight between its ends is reported as sagging, m.
pub const SAG_M: f64 = 3.0;
/// A line counts as inspected when both its sides are inspected over this share (the
/// simulator's criterion).
pub const INSPECTED_SHARE: f64 = 0.9;

/// One side of one line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SideReport {
    pub side: Side,
    /// The vehicles whose passes along this side went into it.
    pub vehicles: Vec<String>,
    /// Some vehicle's pass along it ended.
    pub passed: bool,
    /// Share of the judged length (the line less [`END_MARGIN_M`] at each end) inspected, gaps
    /// under [`BRIDGE_M`] closed.
    pub inspected_share: f64,
    /// Share of the judged length where the rope was detected, no gap closed.
    pub seen_share: f64,
    /// Each stretch not inspected, `[from, to]` m from the line's start, at least
    /// [`MIN_UNCOVERED_M`] long.
    pub uncovered_m: Vec<[f64; 2]>,
}

/// One line of the farm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct LineReport {
    /// The line's index in the prior's layout.
    pub line: usize,
    /// The line's length as the vehicles' line models have it (the prior's when no vehicle
    /// passed it), m.
    pub length_m: f64,
    /// Port, then starboard.
    pub sides: Vec<SideReport>,
    /// Both sides over [`INSPECTED_SHARE`].
    pub inspected: bool,
    /// Stretches of at least [`ROPE_NOT_SEEN_MIN_M`] where neither side saw the rope though
    /// both were passed: a broken or sunken rope, `[from, to]` m.
    pub rope_not_seen_m: Vec<[f64; 2]>,
    /// The largest bow of the rope from straight that a pass measured, m.
    pub bow_m: Option<f64>,
    /// `bow_m` beyond [`SAG_M`].
    pub sagging: bool,
}

/// Every line of a farm of `lines` lines `prior_length_m` long, from the coverage in `maps`
/// (every map of the visit: a vehicle's maps of each of its plans).
pub fn line_reports(lines: usize, prior_length_m: f64, maps: &[FarmMap]) -> Vec<LineReport> {
    (0..lines)
        .map(|line| line_report(line, prior_length_m, maps))
        .collect()
}

fn line_report(line: usize, prior_length_m: f64, maps: &[FarmMap]) -> LineReport {
    let of_side = |side: Side| -> Vec<(&str, &SideCoverage)> {
        maps.iter()
            .flat_map(|m| {
                m.coverage
                    .iter()
                    .filter(move |c| c.line == line && c.side == side)
                    .map(move |c| (m.vehicle_id.as_str(), c))
            })
            .collect()
    };
    let (port, starboard) = (of_side(Side::Port), of_side(Side::Starboard));
    let length_m = port
        .iter()
        .chain(&starboard)
        .map(|(_, c)| c.length_m)
        .filter(|l| l.is_finite() && *l > 0.0)
        .reduce(f64::max)
        .unwrap_or(prior_length_m);
    // Each side is judged along its own passes' line model: the two sides' models differ in
    // length by a metre or two (each pass fits the line's ends anew), and a side's coverage ends
    // where its model ends.
    let judged_of = |sources: &[(&str, &SideCoverage)]| {
        judged_span(
            sources
                .iter()
                .map(|(_, c)| c.length_m)
                .filter(|l| l.is_finite() && *l > 0.0)
                .reduce(f64::max)
                .unwrap_or(length_m),
        )
    };
    let judged = [judged_of(&port), judged_of(&starboard)];
    let sides: Vec<(SideReport, Vec<[f64; 2]>)> = [
        (Side::Port, &port, judged[0]),
        (Side::Starboard, &starboard, judged[1]),
    ]
    .into_iter()
    .map(|(side, sources, judged)| side_report(side, sources, judged))
    .collect();
    let rope_not_seen_m = if sides.iter().all(|(s, _)| s.passed) {
        let unseen: Vec<Vec<[f64; 2]>> = sides
            .iter()
            .zip(judged)
            .map(|((_, seen), judged)| complement(seen, judged))
            .collect();
        intersect(&unseen[0], &unseen[1])
            .into_iter()
            .filter(|s| s[1] - s[0] >= ROPE_NOT_SEEN_MIN_M)
            .collect()
    } else {
        Vec::new()
    };
    let bow_m = port
        .iter()
        .chain(&starboard)
        .filter_map(|(_, c)| c.bow_m)
        .filter(|b| b.is_finite())
        .reduce(f64::max);
    let sides: Vec<SideReport> = sides.into_iter().map(|(s, _)| s).collect();
    LineReport {
        line,
        length_m,
        inspected: sides.iter().all(|s| s.inspected_share >= INSPECTED_SHARE),
        sides,
        rope_not_seen_m,
        bow_m,
        sagging: bow_m.is_some_and(|b| b > SAG_M),
    }
}

/// The part of a line of `length_m` that is judged, `[from, to]`.
fn judged_span(length_m: f64) -> [f64; 2] {
    let margin = END_MARGIN_M.min(length_m / 4.0);
    [margin, length_m - margin]
}

/// One side's report and the stretches seen on it (merged, unbridged).
fn side_report(
    side: Side,
    sources: &[(&str, &SideCoverage)],
    judged: [f64; 2],
) -> (SideReport, Vec<[f64; 2]>) {
    let mut vehicles: Vec<String> = sources.iter().map(|(v, _)| v.to_string()).collect();
    vehicles.sort();
    vehicles.dedup();
    let seen = merge(
        sources
            .iter()
            .flat_map(|(_, c)| c.seen_m.iter().copied())
            .filter(|s| s[0].is_finite() && s[1].is_finite() && s[1] > s[0])
            .collect(),
        0.0,
    );
    let mut bridged = merge(seen.clone(), BRIDGE_M);
    // So is one as short between the judged span's end and the rope seen next to it on a side
    // that was passed: the detector's longest gaps on the simulator lie by the end buoys.
    if sources.iter().any(|(_, c)| c.passed) {
        if let Some(first) = bridged.first_mut() {
            if first[0] > judged[0] && first[0] - judged[0] < BRIDGE_M {
                first[0] = judged[0];
            }
        }
        if let Some(last) = bridged.last_mut() {
            if last[1] < judged[1] && judged[1] - last[1] < BRIDGE_M {
                last[1] = judged[1];
            }
        }
    }
    let span = (judged[1] - judged[0]).max(1e-9);
    let share = |stretches: &[[f64; 2]]| {
        let unseen: f64 = complement(stretches, judged)
            .iter()
            .map(|s| s[1] - s[0])
            .sum();
        (1.0 - unseen / span).clamp(0.0, 1.0)
    };
    let report = SideReport {
        side,
        vehicles,
        passed: sources.iter().any(|(_, c)| c.passed),
        inspected_share: share(&bridged),
        seen_share: share(&seen),
        uncovered_m: complement(&bridged, judged)
            .into_iter()
            .filter(|s| s[1] - s[0] >= MIN_UNCOVERED_M)
            .collect(),
    };
    (report, seen)
}

/// `stretches` sorted and merged where they overlap or lie less than `gap_m` apart.
fn merge(mut stretches: Vec<[f64; 2]>, gap_m: f64) -> Vec<[f64; 2]> {
    stretches.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut out: Vec<[f64; 2]> = Vec::new();
    for s in stretches {
        match out.last_mut() {
            Some(last) if s[0] - last[1] < gap_m || s[0] <= last[1] => last[1] = last[1].max(s[1]),
            _ => out.push(s),
        }
    }
    out
}

/// What of `span` the sorted, merged `stretches` leave out.
fn complement(stretches: &[[f64; 2]], span: [f64; 2]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut at = span[0];
    for s in stretches {
        if s[1] <= at {
            continue;
        }
        if s[0] >= span[1] {
            break;
        }
        if s[0] > at {
            out.push([at, s[0]]);
        }
        at = at.max(s[1]);
    }
    if at < span[1] {
        out.push([at, span[1]]);
    }
    out
}

/// Where two sorted, merged lists of stretches overlap.
fn intersect(a: &[[f64; 2]], b: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (from, to) = (a[i][0].max(b[j][0]), a[i][1].min(b[j][1]));
        if to > from {
            out.push([from, to]);
        }
        if a[i][1] < b[j][1] {
            i += 1;
        } else {
            j += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn side(line: usize, side: Side, seen: &[[f64; 2]], bow_m: Option<f64>) -> SideCoverage {
        SideCoverage {
            line,
            side,
            length_m: 100.0,
            seen_m: seen.to_vec(),
            passed: true,
            bow_m,
        }
    }

    fn map(vehicle: &str, coverage: Vec<SideCoverage>) -> FarmMap {
        FarmMap {
            vehicle_id: vehicle.into(),
            coverage,
            ..FarmMap::default()
        }
    }

    #[test]
    fn short_detector_gaps_close_and_a_real_miss_is_listed_in_metres() {
        let maps = [map(
            "sim-1",
            vec![
                side(
                    0,
                    Side::Port,
                    &[[0.5, 40.0], [41.0, 60.0], [72.0, 99.5]],
                    Some(1.2),
                ),
                side(0, Side::Starboard, &[[1.0, 99.0]], Some(0.8)),
            ],
        )];
        let report = &line_reports(1, 100.0, &maps)[0];
        let port = &report.sides[0];
        assert_eq!(port.uncovered_m, vec![[60.0, 72.0]]);
        assert!((port.inspected_share - (1.0 - 12.0 / 96.0)).abs() < 1e-9);
        assert!((port.seen_share - (1.0 - 13.0 / 96.0)).abs() < 1e-9);
        assert!(report.sides[1].uncovered_m.is_empty());
        assert!((report.sides[1].inspected_share - 1.0).abs() < 1e-9);
        assert!(!report.inspected, "port is inspected over 87.5 % only");
        assert_eq!(report.bow_m, Some(1.2));
        assert!(!report.sagging);
        // The starboard side saw the rope where port did not: no rope is missing.
        assert!(report.rope_not_seen_m.is_empty());
    }

    #[test]
    fn a_short_gap_by_an_end_buoy_closes_on_a_passed_side_and_a_long_one_is_listed() {
        let report = &line_reports(
            1,
            100.0,
            &[map(
                "sim-2",
                vec![
                    side(0, Side::Port, &[[5.5, 99.0]], None),
                    side(0, Side::Starboard, &[[9.0, 92.0]], None),
                ],
            )],
        )[0];
        assert!(
            report.sides[0].uncovered_m.is_empty(),
            "{:?}",
            report.sides[0]
        );
        assert_eq!(
            report.sides[1].uncovered_m,
            vec![[2.0, 9.0], [92.0, 98.0]],
            "{:?}",
            report.sides[1]
        );
    }

    #[test]
    fn each_side_is_judged_along_its_own_passes_line_length() {
        // The port pass modelled the line 102.9 m long, the starboard pass 101.5 m; starboard's
        // coverage ends 2 m before its own model's end, which is not judged.
        let mut port = side(0, Side::Port, &[[0.0, 102.9]], None);
        port.length_m = 102.9;
        let mut starboard = side(0, Side::Starboard, &[[0.0, 99.5]], None);
        starboard.length_m = 101.5;
        let report = &line_reports(1, 100.0, &[map("sim-3", vec![port, starboard])])[0];
        assert_eq!(report.length_m, 102.9);
        assert!(
            report.sides[1].uncovered_m.is_empty(),
            "{:?}",
            report.sides[1]
        );
        assert!((report.sides[1].inspected_share - 1.0).abs() < 1e-9);
        assert!(report.rope_not_seen_m.is_empty());
    }

    #[test]
    fn two_vehicles_on_one_side_make_one_side_and_a_line_nobody_passed_is_all_uncovered() {
        let maps = [
            map("sim-2", vec![side(1, Side::Port, &[[0.0, 50.0]], None)]),
            map("sim-1", vec![side(1, Side::Port, &[[49.0, 100.0]], None)]),
        ];
        let reports = line_reports(3, 100.0, &maps);
        let port = &reports[1].sides[0];
        assert_eq!(port.vehicles, ["sim-1", "sim-2"]);
        assert!(port.uncovered_m.is_empty());
        // Nobody passed its starboard side: uncovered over the judged length, the line not
        // inspected, and no claim about its rope.
        let starboard = &reports[1].sides[1];
        assert!(!starboard.passed && starboard.vehicles.is_empty());
        assert_eq!(starboard.uncovered_m, vec![[2.0, 98.0]]);
        assert!(!reports[1].inspected && reports[1].rope_not_seen_m.is_empty());
        // A line no map mentions has the prior's length.
        assert_eq!(reports[2].length_m, 100.0);
        assert_eq!(reports[2].sides[0].inspected_share, 0.0);
    }

    #[test]
    fn a_stretch_neither_side_saw_is_a_missing_rope_and_a_deep_bow_sags() {
        let maps = [map(
            "sim-1",
            vec![
                side(2, Side::Port, &[[0.0, 30.0], [45.0, 100.0]], Some(3.4)),
                side(2, Side::Starboard, &[[0.0, 35.0], [42.0, 100.0]], Some(2.9)),
            ],
        )];
        let report = &line_reports(3, 100.0, &maps)[2];
        assert_eq!(report.rope_not_seen_m, vec![[35.0, 42.0]]);
        assert_eq!(report.sides[0].uncovered_m, vec![[30.0, 45.0]]);
        assert!(report.sagging && report.bow_m == Some(3.4));
    }

    #[test]
    fn hostile_numbers_from_a_vehicle_do_not_poison_the_report() {
        let mut bad = side(
            0,
            Side::Port,
            &[[f64::NAN, 10.0], [20.0, 10.0], [30.0, 60.0]],
            Some(f64::NAN),
        );
        bad.length_m = f64::INFINITY;
        let reports = line_reports(1, 100.0, &[map("sim-1", vec![bad])]);
        let port = &reports[0].sides[0];
        assert_eq!(reports[0].length_m, 100.0);
        assert_eq!(port.uncovered_m, vec![[2.0, 30.0], [60.0, 98.0]]);
        assert_eq!(reports[0].bow_m, None);
    }
}
