//! The farm map: straight lines through the mapped buoys, one piece per farm line, each constrained
//! to the prior farm heading within a tolerance; buoys assigned to lines; ends and uncertainty.
//!
//! Works on buoy estimates (from the clusterer), never on raw detections or truth; no IO.

use super::error::PerceptionError;
use super::vbgmm::Component;
use hardware::pose::wrap_angle;

/// The circuit round a farm outline at `margin_m`, closed: clockwise seen from above with the farm
/// to starboard, from the corner before line 0's start. `center` (north, east), `heading_rad` the
/// lines' direction; used by the inspection's survey and by `sss evaluate`.
pub fn farm_circuit(
    center: [f64; 2],
    heading_rad: f64,
    lines: usize,
    spacing_m: f64,
    line_length_m: f64,
    margin_m: f64,
) -> Vec<[f64; 2]> {
    let (along, across) = (
        [heading_rad.cos(), heading_rad.sin()],
        [-heading_rad.sin(), heading_rad.cos()],
    );
    let half_len = line_length_m / 2.0 + margin_m;
    let half_width = lines.saturating_sub(1) as f64 * spacing_m / 2.0 + margin_m;
    let at = |a: f64, x: f64| {
        [
            center[0] + a * along[0] + x * across[0],
            center[1] + a * along[1] + x * across[1],
        ]
    };
    vec![
        at(-half_len, -half_width),
        at(half_len, -half_width),
        at(half_len, half_width),
        at(-half_len, half_width),
        at(-half_len, -half_width),
    ]
}

/// Grid steps across the heading tolerance before the golden-section refinement.
const HEADING_GRID_STEPS: usize = 64;
/// Golden-section refinement iterations (shrinks the bracket by 0.618 each).
const HEADING_REFINE_ITERS: usize = 40;
/// Neighbouring lines' buoys must lie at least this far apart across the heading, m. A line's
/// buoys wander about +-0.5 m with its bow and waves (sim/farm.rs), and farm lines are 5-10 m
/// apart (sam-system.md: 10 m; commercial: 8 m): closer groups are one line split in two, which
/// happens when only some lines' buoys were seen.
pub const MIN_LINE_GAP_M: f64 = 2.0;

/// A buoy as the map sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapBuoy {
    pub north_m: f64,
    pub east_m: f64,
    /// One-sigma position uncertainty, m.
    pub std_m: f64,
}

impl From<&Component> for MapBuoy {
    fn from(c: &Component) -> Self {
        let m = c.mean_covariance();
        MapBuoy {
            north_m: c.mean[0],
            east_m: c.mean[1],
            std_m: (0.5 * (m[0][0] + m[1][1])).max(0.0).sqrt(),
        }
    }
}

/// One farm line.
#[derive(Debug, Clone, PartialEq)]
pub struct FarmLine {
    /// Ends (north_m, east_m), ordered along `heading_rad`.
    pub start: [f64; 2],
    pub end: [f64; 2],
    /// The line's own heading, within the tolerance of the prior, rad.
    pub heading_rad: f64,
    /// One-sigma uncertainty of the line's lateral position, m.
    pub lateral_std_m: f64,
    /// RMS lateral residual of its buoys, m.
    pub rms_m: f64,
    /// Indices into the input buoys, ordered along the line.
    pub buoy_ids: Vec<usize>,
}

/// The fitted map.
#[derive(Debug, Clone, PartialEq)]
pub struct FarmMapFit {
    /// The common heading that best aligns all lines, rad.
    pub heading_rad: f64,
    /// Lines ordered from port to starboard looking along the heading.
    pub lines: Vec<FarmLine>,
}

/// Fitting entry point.
#[derive(Debug, Clone, Copy, Default)]
pub struct FarmMap;

impl FarmMap {
    /// Fit `expected_lines` parallel-ish lines through `buoys`, headings within
    /// `prior_heading_rad +- tolerance_rad` (lines are undirected: heading and heading + pi agree).
    pub fn fit(
        buoys: &[MapBuoy],
        prior_heading_rad: f64,
        tolerance_rad: f64,
        expected_lines: usize,
    ) -> Result<FarmMapFit, PerceptionError> {
        if let Some(index) = buoys
            .iter()
            .position(|b| !(b.north_m.is_finite() && b.east_m.is_finite() && b.std_m.is_finite()))
        {
            return Err(PerceptionError::NonFinitePoint { index });
        }
        if expected_lines == 0 {
            return Err(PerceptionError::BadConfig {
                name: "expected_lines",
                value: 0.0,
                why: "must be at least 1",
            });
        }
        if !(prior_heading_rad.is_finite() && tolerance_rad.is_finite() && tolerance_rad >= 0.0) {
            return Err(PerceptionError::BadConfig {
                name: "tolerance_rad",
                value: tolerance_rad,
                why: "heading and tolerance must be finite, tolerance >= 0",
            });
        }
        if buoys.len() < expected_lines {
            return Err(PerceptionError::TooFewPoints {
                what: "farm map buoys",
                got: buoys.len(),
                needed: expected_lines,
            });
        }
        let tol = tolerance_rad.min(std::f64::consts::FRAC_PI_2);
        let cost = |h: f64| partition_lateral(buoys, h, expected_lines).0;
        // Coarse grid, then golden section around the best cell.
        let step = 2.0 * tol / HEADING_GRID_STEPS as f64;
        let mut best = (cost(prior_heading_rad), prior_heading_rad);
        for i in 0..=HEADING_GRID_STEPS {
            let h = prior_heading_rad - tol + step * i as f64;
            let c = cost(h);
            if c < best.0 {
                best = (c, h);
            }
        }
        let (mut a, mut b) = (
            (best.1 - step).max(prior_heading_rad - tol),
            (best.1 + step).min(prior_heading_rad + tol),
        );
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..HEADING_REFINE_ITERS {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if cost(x1) <= cost(x2) {
                b = x2;
            } else {
                a = x1;
            }
        }
        let mid = 0.5 * (a + b);
        let heading = if cost(mid) <= best.0 { mid } else { best.1 };
        let (_, groups) = partition_lateral(buoys, heading, expected_lines);
        let centres: Vec<f64> = groups
            .iter()
            .map(|g| g.iter().map(|&i| lateral(&buoys[i], heading)).sum::<f64>() / g.len() as f64)
            .collect();
        if let Some(gap_m) = centres
            .windows(2)
            .map(|w| w[1] - w[0])
            .find(|&gap| gap < MIN_LINE_GAP_M)
        {
            return Err(PerceptionError::LinesNotSeparated {
                gap_m,
                needed_m: MIN_LINE_GAP_M,
            });
        }
        let lines = groups
            .iter()
            .map(|g| fit_line(buoys, g, heading, prior_heading_rad, tol))
            .collect();
        Ok(FarmMapFit {
            heading_rad: wrap_angle(heading),
            lines,
        })
    }
}

/// Lateral coordinate (starboard of heading) of a buoy.
fn lateral(b: &MapBuoy, h: f64) -> f64 {
    -b.north_m * h.sin() + b.east_m * h.cos()
}

/// Optimal 1-D partition of the lateral coordinates into `k` contiguous groups (dynamic
/// programming on the sorted values): (sum of squared deviations, groups port to starboard).
fn partition_lateral(buoys: &[MapBuoy], h: f64, k: usize) -> (f64, Vec<Vec<usize>>) {
    let mut order: Vec<(f64, usize)> = buoys
        .iter()
        .enumerate()
        .map(|(i, b)| (lateral(b, h), i))
        .collect();
    order.sort_by(|x, y| x.0.total_cmp(&y.0));
    let n = order.len();
    let mut p1 = vec![0.0; n + 1];
    let mut p2 = vec![0.0; n + 1];
    let base = order.first().map_or(0.0, |o| o.0);
    for (i, o) in order.iter().enumerate() {
        let v = o.0 - base;
        p1[i + 1] = p1[i] + v;
        p2[i + 1] = p2[i] + v * v;
    }
    let sse = |a: usize, b: usize| {
        let m = (b - a) as f64;
        let s = p1[b] - p1[a];
        (p2[b] - p2[a] - s * s / m).max(0.0)
    };
    // cost[j][i]: best cost of the first i values in j groups; cut[j][i]: start of the last group.
    let mut cost = vec![vec![f64::INFINITY; n + 1]; k + 1];
    let mut cut = vec![vec![0usize; n + 1]; k + 1];
    cost[0][0] = 0.0;
    for j in 1..=k {
        for i in j..=n {
            for s in (j - 1)..i {
                let c = cost[j - 1][s] + sse(s, i);
                if c < cost[j][i] {
                    cost[j][i] = c;
                    cut[j][i] = s;
                }
            }
        }
    }
    let mut groups = Vec::with_capacity(k);
    let mut i = n;
    for j in (1..=k).rev() {
        let s = cut[j][i];
        groups.push(order[s..i].iter().map(|o| o.1).collect::<Vec<_>>());
        i = s;
    }
    groups.reverse();
    (cost[k][n], groups)
}

/// A line through one group: its own total-least-squares heading clamped to the prior's interval.
fn fit_line(buoys: &[MapBuoy], ids: &[usize], common: f64, prior: f64, tol: f64) -> FarmLine {
    let m = ids.len() as f64;
    let (cn, ce) = ids.iter().fold((0.0, 0.0), |a, &i| {
        (a.0 + buoys[i].north_m / m, a.1 + buoys[i].east_m / m)
    });
    let mut heading = common;
    if ids.len() >= 2 {
        let (mut snn, mut see, mut sne) = (0.0, 0.0, 0.0);
        for &i in ids {
            let (a, b) = (buoys[i].north_m - cn, buoys[i].east_m - ce);
            snn += a * a;
            see += b * b;
            sne += a * b;
        }
        let tls = 0.5 * (2.0 * sne).atan2(snn - see);
        // Undirected: take the representative of tls (mod pi) nearest the prior, then clamp.
        let offset = wrap_angle(2.0 * (tls - prior)) / 2.0;
        heading = prior + offset.clamp(-tol, tol);
    }
    let (s, c) = heading.sin_cos();
    let mut along: Vec<(f64, usize)> = ids
        .iter()
        .map(|&i| ((buoys[i].north_m - cn) * c + (buoys[i].east_m - ce) * s, i))
        .collect();
    along.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (lo, hi) = (
        along.first().map_or(0.0, |a| a.0),
        along.last().map_or(0.0, |a| a.0),
    );
    let ss: f64 = ids
        .iter()
        .map(|&i| {
            let r = -(buoys[i].north_m - cn) * s + (buoys[i].east_m - ce) * c;
            r * r
        })
        .sum();
    let scatter = if ids.len() >= 3 { ss / (m - 2.0) } else { 0.0 };
    let own: f64 = ids.iter().map(|&i| buoys[i].std_m.powi(2)).sum::<f64>() / m;
    FarmLine {
        start: [cn + lo * c, ce + lo * s],
        end: [cn + hi * c, ce + hi * s],
        heading_rad: wrap_angle(heading),
        lateral_std_m: ((own + scatter) / m).sqrt(),
        rms_m: (ss / m).sqrt(),
        buoy_ids: along.iter().map(|a| a.1).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn buoy(n: f64, e: f64) -> MapBuoy {
        MapBuoy {
            north_m: n,
            east_m: e,
            std_m: 0.1,
        }
    }

    #[test]
    fn two_lines_of_the_small_farm_are_recovered() {
        // sam-system.md small algae farm: buoys at east -5 and +5, north 4, 9, 14.
        let b = [
            buoy(4.0, -5.0),
            buoy(4.0, 5.0),
            buoy(14.0, -5.0),
            buoy(14.0, 5.0),
            buoy(9.0, -5.0),
            buoy(9.0, 5.0),
        ];
        let fit = FarmMap::fit(&b, 0.05, 0.2, 2).unwrap();
        assert!(fit.heading_rad.abs() < 1e-6, "{}", fit.heading_rad);
        assert_eq!(fit.lines.len(), 2);
        assert_eq!(fit.lines[0].buoy_ids, vec![0, 4, 2]);
        assert_eq!(fit.lines[1].buoy_ids, vec![1, 5, 3]);
        let l = &fit.lines[0];
        assert!(
            (l.start[0] - 4.0).abs() < 1e-6
                && (l.end[0] - 14.0).abs() < 1e-6
                && (l.start[1] + 5.0).abs() < 1e-6
        );
        assert!(l.lateral_std_m > 0.05 && l.lateral_std_m < 0.1);
    }

    #[test]
    fn heading_stays_within_the_tolerance() {
        // Buoys on a line at 30 deg; prior 0 with 10 deg tolerance: the fit must stop at 10 deg.
        let h = 30f64.to_radians();
        let b: Vec<MapBuoy> = (0..5)
            .map(|i| buoy(i as f64 * 5.0 * h.cos(), i as f64 * 5.0 * h.sin()))
            .collect();
        let fit = FarmMap::fit(&b, 0.0, 10f64.to_radians(), 1).unwrap();
        assert!((fit.lines[0].heading_rad - 10f64.to_radians()).abs() < 1e-9);
        assert!(fit.lines[0].rms_m > 1.0);
    }

    #[test]
    fn one_line_of_buoys_is_not_split_into_two_lines() {
        // Only line 0 of a two-line farm was seen: no second line may be invented next to it.
        let b: Vec<MapBuoy> = (0..6)
            .map(|i| buoy(i as f64 * 5.0, 0.1 * (i % 2) as f64))
            .collect();
        assert!(matches!(
            FarmMap::fit(&b, 0.0, 0.1, 2),
            Err(PerceptionError::LinesNotSeparated { .. })
        ));
        assert_eq!(FarmMap::fit(&b, 0.0, 0.1, 1).unwrap().lines.len(), 1);
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(FarmMap::fit(&[buoy(0.0, 0.0)], 0.0, 0.1, 2).is_err());
        assert!(FarmMap::fit(&[buoy(f64::NAN, 0.0)], 0.0, 0.1, 1).is_err());
        assert!(FarmMap::fit(&[buoy(0.0, 0.0)], 0.0, 0.1, 0).is_err());
        let one = FarmMap::fit(&[buoy(1.0, 2.0)], 0.0, 0.1, 1).unwrap();
        assert_eq!(one.lines[0].start, one.lines[0].end);
    }
}
