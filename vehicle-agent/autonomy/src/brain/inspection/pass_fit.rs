//! The line refitted through a whole pass's rope detections at the pass's end: a long baseline
//! that places the line's other side and the next line better than the last few metres' fit.
//! Pure geometry in the local frame.

use hardware::pose::wrap_angle;

use super::geometry::{unit, LineGeom};
use super::MIN_ROPE_INLIERS;
use crate::brain::survey_map::{fit_line_trimmed, Quadratic};

/// A pass's detections farther than this from their own line are not the rope, m.
pub const PASS_FIT_TRIM_M: f64 = 1.0;
/// Largest correction of a line's position at a pass's end for the rope's bow, m.
pub const BOW_MAX_M: f64 = 3.0;
/// Detections this far beyond a line's ends still count for its rope, m.
pub const PASS_END_MARGIN_M: f64 = 1.0;
/// A pass's detections must cover this share of the line to place it.
pub const PASS_FIT_MIN_SPAN: f64 = 0.3;

/// The line through a pass's detections `points`, with the ends of `expected` (the line the
/// pass flew by) put on it; `travel` is the pass's direction of travel. `None` when the
/// detections are too few, too short or turn more than `max_angle_rad` from `expected`.
///
/// The line keeps the whole pass's direction but goes through the rope where the pass ended
/// (a long rope bows by metres, and the next pass starts there): a quadratic through the
/// detections' offsets, read at the last one. Only detections along the line count: beyond its
/// end buoys the ropes run down to their anchors, and a stretch of detections there, read as
/// the rope's end, turned the line by degrees and moved its end by metres.
pub fn refit_line(
    points: &[[f64; 2]],
    expected: &LineGeom,
    travel: [f64; 2],
    max_angle_rad: f64,
) -> Option<LineGeom> {
    let (e0, ed) = (expected.start, unit(expected.start, expected.end));
    let length = expected.length_m();
    let along_line: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|q| {
            let s = (q[0] - e0[0]) * ed[0] + (q[1] - e0[1]) * ed[1];
            (-PASS_END_MARGIN_M..=length + PASS_END_MARGIN_M).contains(&s)
        })
        .collect();
    let (c, d) = fit_line_trimmed(&along_line, PASS_FIT_TRIM_M)?;
    // Along and across the fitted line, the detections within the trim: they place the rope's
    // end.
    let normal = [-d[1], d[0]];
    let samples: Vec<(f64, f64)> = along_line
        .iter()
        .map(|q| {
            let (dn, de) = (q[0] - c[0], q[1] - c[1]);
            (dn * d[0] + de * d[1], dn * normal[0] + de * normal[1])
        })
        .filter(|(_, r)| r.abs() <= PASS_FIT_TRIM_M)
        .collect();
    let (lo, hi) = along_line
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
            let s = (q[0] - c[0]) * d[0] + (q[1] - c[1]) * d[1];
            (lo.min(s), hi.max(s))
        });
    let turn = wrap_angle(d[1].atan2(d[0]) - expected.heading_rad()).abs();
    let turn = turn.min(std::f64::consts::PI - turn);
    if along_line.len() < MIN_ROPE_INLIERS
        || hi - lo < PASS_FIT_MIN_SPAN * length
        || turn > max_angle_rad
    {
        return None;
    }
    let end_s = if d[0] * travel[0] + d[1] * travel[1] >= 0.0 {
        hi
    } else {
        lo
    };
    let shift = Quadratic::fit(&samples)
        .map_or(0.0, |q| q.at(end_s))
        .clamp(-BOW_MAX_M, BOW_MAX_M);
    let c = [c[0] + shift * normal[0], c[1] + shift * normal[1]];
    let on_line = |q: [f64; 2]| {
        let s = (q[0] - c[0]) * d[0] + (q[1] - c[1]) * d[1];
        [c[0] + s * d[0], c[1] + s * d[1]]
    };
    Some(LineGeom {
        start: on_line(expected.start),
        end: on_line(expected.end),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINE: LineGeom = LineGeom {
        start: [0.0, 0.0],
        end: [30.0, 0.0],
    };
    const NORTH: [f64; 2] = [1.0, 0.0];

    /// Detections every 0.1 m along north from `from` to `to`, `east(n)` east of the line.
    fn rope(from: f64, to: f64, east: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
        let n = ((to - from) / 0.1).round() as usize;
        (0..=n)
            .map(|i| {
                let north = from + i as f64 * 0.1;
                [north, east(north)]
            })
            .collect()
    }

    #[test]
    fn a_straight_rope_off_the_map_moves_the_line_onto_it() {
        let fit = refit_line(&rope(0.0, 30.0, |_| 1.5), &LINE, NORTH, 0.3).unwrap();
        assert!((fit.start[1] - 1.5).abs() < 1e-9 && (fit.end[1] - 1.5).abs() < 1e-9);
        assert!((fit.start[0] - 0.0).abs() < 1e-9 && (fit.end[0] - 30.0).abs() < 1e-9);
    }

    #[test]
    fn detections_beyond_the_line_end_do_not_turn_it() {
        // Kelp or a mooring leg beyond the far end buoy, 2 m to the east: 8 m of detections.
        let mut points = rope(0.0, 30.0, |_| 0.0);
        points.extend(rope(33.0, 41.0, |_| 2.2));
        let fit = refit_line(&points, &LINE, NORTH, 0.3).unwrap();
        assert!(fit.start[1].abs() < 1e-9, "{fit:?}");
        assert!(fit.end[1].abs() < 1e-9, "{fit:?}");
    }

    #[test]
    fn the_line_goes_through_the_rope_where_the_pass_ended() {
        // A rope bowed 1 m to the east at its middle; travelling north the pass ends at its
        // north end, travelling south at its south end, and both ends lie on the chord.
        let bow = |n: f64| 1.0 - ((n - 15.0) / 15.0).powi(2);
        let points = rope(0.0, 30.0, bow);
        let north = refit_line(&points, &LINE, NORTH, 0.3).unwrap();
        let south = refit_line(&points, &LINE, [-1.0, 0.0], 0.3).unwrap();
        // The straight fit lies at the bow's mean (2/3 m); the line is moved onto the rope's
        // end, where it is on the chord again.
        let at = |l: &LineGeom, n: f64| l.start[1] + (l.end[1] - l.start[1]) * n / 30.0;
        assert!(at(&north, 30.0).abs() < 0.01, "{north:?}");
        assert!(at(&south, 0.0).abs() < 0.01, "{south:?}");
    }

    #[test]
    fn too_few_or_too_short_or_turned_detections_place_nothing() {
        assert_eq!(
            refit_line(&rope(0.0, 0.5, |_| 0.0), &LINE, NORTH, 0.3),
            None
        );
        assert_eq!(
            refit_line(&rope(0.0, 5.0, |_| 0.0), &LINE, NORTH, 0.3),
            None
        );
        let turned = rope(0.0, 30.0, |n| n * 0.5);
        assert_eq!(refit_line(&turned, &LINE, NORTH, 0.3), None);
    }
}
