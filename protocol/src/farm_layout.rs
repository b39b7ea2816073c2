//! Where a farm prior puts its lines and buoys, in a local frame: the one geometry of a prior
//! that the vehicle flies and the shore reports against, so the two cannot disagree.

use crate::geo::LocalFrame;
use crate::FarmPrior;

/// One line of a prior farm, in north/east metres of a local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PriorLine {
    /// 0 is the line farthest to port of the lines' direction.
    pub index: usize,
    pub start_ne_m: (f64, f64),
    pub end_ne_m: (f64, f64),
    /// Buoys evenly spaced from start to end, both ends included.
    pub buoys_ne_m: Vec<(f64, f64)>,
}

impl FarmPrior {
    /// The prior's lines, parallel at `spacing_m` about its centre along `heading_deg`.
    pub fn layout(&self, frame: &LocalFrame) -> Vec<PriorLine> {
        let (center_n, center_e) = frame.to_local(self.center_lat, self.center_lon);
        let heading_rad = self.heading_deg.to_radians();
        let (along_n, along_e) = (heading_rad.cos(), heading_rad.sin());
        let (across_n, across_e) = (-heading_rad.sin(), heading_rad.cos());
        let half_length_m = self.line_length_m / 2.0;
        (0..self.lines)
            .map(|index| {
                let offset_m = (index as f64 - (self.lines as f64 - 1.0) / 2.0) * self.spacing_m;
                let (mid_n, mid_e) = (
                    center_n + offset_m * across_n,
                    center_e + offset_m * across_e,
                );
                let start = (
                    mid_n - half_length_m * along_n,
                    mid_e - half_length_m * along_e,
                );
                let end = (
                    mid_n + half_length_m * along_n,
                    mid_e + half_length_m * along_e,
                );
                let gaps = self.buoys_per_line.saturating_sub(1).max(1) as f64;
                let buoys_ne_m = (0..self.buoys_per_line)
                    .map(|b| {
                        let t = b as f64 / gaps;
                        (
                            start.0 + t * (end.0 - start.0),
                            start.1 + t * (end.1 - start.1),
                        )
                    })
                    .collect();
                PriorLine {
                    index,
                    start_ne_m: start,
                    end_ne_m: end,
                    buoys_ne_m,
                }
            })
            .collect()
    }
}

/// Where the vehicle surfaces for its fix before circling a farm: from the circuit's first
/// `corner` along `back` (the unit direction away from the first leg), at least `run_m` (the
/// surface run before the dive by the corner) and at least `leg_m` from `home` (so the fix shows
/// how far the dead reckoning drifted on the way). The vehicle flies to it; the shore works out
/// the vehicle's way in from it, so both use this one solve.
pub fn fix_before_corner(
    home: [f64; 2],
    corner: [f64; 2],
    back: [f64; 2],
    leg_m: f64,
    run_m: f64,
) -> [f64; 2] {
    // |corner + s * back - home| = leg_m, the smallest s >= 0.
    let w = [corner[0] - home[0], corner[1] - home[1]];
    let b = w[0] * back[0] + w[1] * back[1];
    let c = w[0] * w[0] + w[1] * w[1] - leg_m * leg_m;
    let far_enough = if c >= 0.0 {
        0.0
    } else {
        -b + (b * b - c).sqrt()
    };
    let s = far_enough.max(run_m.max(0.0));
    [corner[0] + s * back[0], corner[1] + s * back[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_lie_about_the_centre_across_their_heading_with_buoys_end_to_end() {
        let frame = LocalFrame::new(58.25, 11.45);
        let (center_lat, center_lon) = frame.to_geo(100.0, 50.0);
        let prior = FarmPrior {
            center_lat,
            center_lon,
            heading_deg: 90.0,
            lines: 3,
            line_length_m: 40.0,
            spacing_m: 10.0,
            buoys_per_line: 5,
            rope_depth_m: 2.0,
        };
        let lines = prior.layout(&frame);
        assert_eq!(lines.len(), 3);
        let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) < 1e-6;
        // Running east, index 0 lies to port (north).
        assert!(close(lines[0].start_ne_m, (110.0, 30.0)), "{:?}", lines[0]);
        assert!(close(lines[0].end_ne_m, (110.0, 70.0)));
        assert!(close(lines[2].start_ne_m, (90.0, 30.0)));
        assert_eq!(lines[1].buoys_ne_m.len(), 5);
        assert!(close(lines[1].buoys_ne_m[0], (100.0, 30.0)));
        assert!(close(lines[1].buoys_ne_m[2], (100.0, 50.0)));
        assert!(close(lines[1].buoys_ne_m[4], (100.0, 70.0)));
    }
}
