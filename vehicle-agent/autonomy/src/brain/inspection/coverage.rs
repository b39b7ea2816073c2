//! What the passes saw of each line side: bins along the line marked where the sidescan
//! detected the rope at the plan's standoff, and how far the rope bowed from straight. The
//! vehicle publishes them in its farm map; the shore's inspection report is made from them, since
//! the vehicle's position estimate drifts metres from the rope it follows by sonar and so its
//! track cannot say what was imaged.

use protocol::{Side, SideCoverage};

use super::geometry::LineGeom;

/// Coverage is kept in bins of this length along each line, m.
pub const COVERAGE_BIN_M: f64 = 0.5;
/// A rope detected farther than this from the standoff (horizontally, from the vehicle) was not
/// imaged at the range the plan asks for, m: the simulator's scoring band.
pub const SEEN_BAND_M: f64 = 1.0;
/// The bow is measured on the median offset of the detections in bins of this length, m.
const BOW_BIN_M: f64 = 5.0;
/// A bow bin needs this many detections to count.
const BOW_BIN_MIN_DETECTIONS: usize = 3;

/// One line side's bins.
#[derive(Debug, Clone)]
struct SideSeen {
    line: usize,
    side: Side,
    length_m: f64,
    bins: Vec<bool>,
    passed: bool,
    bow_m: Option<f64>,
}

/// Every line side passed so far, in the order first passed.
#[derive(Debug, Clone, Default)]
pub struct Coverage {
    sides: Vec<SideSeen>,
}

impl Coverage {
    /// A pass along `side` of `line` begins: the side is listed (unseen) from now on.
    pub fn begin(&mut self, line: usize, side: Side, geom: &LineGeom) {
        self.side_mut(line, side, geom);
    }

    fn side_mut(&mut self, line: usize, side: Side, geom: &LineGeom) -> &mut SideSeen {
        let at = match self
            .sides
            .iter()
            .position(|s| s.line == line && s.side == side)
        {
            Some(at) => at,
            None => {
                let length_m = geom.length_m();
                self.sides.push(SideSeen {
                    line,
                    side,
                    length_m,
                    bins: vec![false; (length_m / COVERAGE_BIN_M).ceil().max(1.0) as usize],
                    passed: false,
                    bow_m: None,
                });
                self.sides.len() - 1
            }
        };
        &mut self.sides[at]
    }

    /// A rope detection at `rope` (north, east) while the vehicle at `vehicle` passes along
    /// `side` of `line`, whose model is `geom`: marks its bin when it lies at the standoff.
    pub fn see(
        &mut self,
        line: usize,
        side: Side,
        geom: &LineGeom,
        vehicle: [f64; 2],
        rope: [f64; 2],
        standoff_m: f64,
    ) {
        let range_m = (rope[0] - vehicle[0]).hypot(rope[1] - vehicle[1]);
        let seen = self.side_mut(line, side, geom);
        if (range_m - standoff_m).abs() > SEEN_BAND_M {
            return;
        }
        let (along, _) = along_and_offset(geom, rope);
        if !(0.0..seen.length_m).contains(&along) {
            return;
        }
        let bin = ((along / COVERAGE_BIN_M) as usize).min(seen.bins.len() - 1);
        seen.bins[bin] = true;
    }

    /// The pass along `side` of `line` ended; `detections` are every rope detection it
    /// accepted, from which the rope's bow is measured.
    pub fn pass_ended(
        &mut self,
        line: usize,
        side: Side,
        geom: &LineGeom,
        detections: &[[f64; 2]],
    ) {
        let seen = self.side_mut(line, side, geom);
        seen.passed = true;
        if let Some(bow) = bow_m(geom, detections) {
            seen.bow_m = Some(bow);
        }
    }

    /// Each side passed, for the farm map.
    pub fn report(&self) -> Vec<SideCoverage> {
        self.sides
            .iter()
            .map(|s| SideCoverage {
                line: s.line,
                side: s.side,
                length_m: s.length_m,
                seen_m: stretches(&s.bins),
                passed: s.passed,
                bow_m: s.bow_m,
            })
            .collect()
    }
}

/// Where `p` lies along `geom` from its start, and to starboard of it, m.
fn along_and_offset(geom: &LineGeom, p: [f64; 2]) -> (f64, f64) {
    let len = geom.length_m().max(1e-9);
    let d = [
        (geom.end[0] - geom.start[0]) / len,
        (geom.end[1] - geom.start[1]) / len,
    ];
    let (dn, de) = (p[0] - geom.start[0], p[1] - geom.start[1]);
    (dn * d[0] + de * d[1], de * d[0] - dn * d[1])
}

/// The runs of marked bins as `[from, to]` m.
fn stretches(bins: &[bool]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, seen) in bins.iter().chain(std::iter::once(&false)).enumerate() {
        match (seen, start) {
            (true, None) => start = Some(i),
            (false, Some(from)) => {
                out.push([from as f64 * COVERAGE_BIN_M, i as f64 * COVERAGE_BIN_M]);
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// The largest distance of the detected rope (median offset per [`BOW_BIN_M`] bin) from the
/// straight line between its first and last bins; `None` with fewer than three bins.
fn bow_m(geom: &LineGeom, detections: &[[f64; 2]]) -> Option<f64> {
    let mut bins: std::collections::BTreeMap<i64, Vec<f64>> = std::collections::BTreeMap::new();
    for &p in detections {
        let (along, offset) = along_and_offset(geom, p);
        bins.entry((along / BOW_BIN_M).floor() as i64)
            .or_default()
            .push(offset);
    }
    let profile: Vec<(f64, f64)> = bins
        .into_iter()
        .filter(|(_, v)| v.len() >= BOW_BIN_MIN_DETECTIONS)
        .map(|(bin, mut v)| {
            v.sort_by(f64::total_cmp);
            ((bin as f64 + 0.5) * BOW_BIN_M, v[v.len() / 2])
        })
        .collect();
    let (&(s0, r0), &(s1, r1)) = (profile.first()?, profile.last()?);
    if profile.len() < 3 || s1 - s0 <= 0.0 {
        return None;
    }
    profile
        .iter()
        .map(|&(s, r)| (r - (r0 + (r1 - r0) * (s - s0) / (s1 - s0))).abs())
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINE: LineGeom = LineGeom {
        start: [0.0, 0.0],
        end: [100.0, 0.0],
    };

    #[test]
    fn detections_at_the_standoff_mark_their_stretch_and_others_do_not() {
        let mut c = Coverage::default();
        // Along the line's starboard side (east of a line heading north), rope seen 3 m away.
        for k in 0..40 {
            let s = 10.0 + k as f64 * 0.25;
            c.see(1, Side::Starboard, &LINE, [s, 3.0], [s, 0.0], 3.0);
        }
        // Seen 6 m away: not at the standoff.
        for k in 0..40 {
            let s = 50.0 + k as f64 * 0.25;
            c.see(1, Side::Starboard, &LINE, [s, 6.0], [s, 0.0], 3.0);
        }
        let report = c.report();
        assert_eq!(report.len(), 1);
        let side = &report[0];
        assert_eq!(
            (side.line, side.side, side.passed),
            (1, Side::Starboard, false)
        );
        assert_eq!(side.seen_m, vec![[10.0, 20.0]]);
        assert!((side.length_m - 100.0).abs() < 1e-9);
    }

    #[test]
    fn a_bowed_rope_reports_its_bow_and_a_straight_one_none_to_speak_of() {
        let bowed: Vec<[f64; 2]> = (0..400)
            .map(|k| {
                let s = k as f64 * 0.25;
                let x = s / 100.0;
                [s, 2.0 * 4.0 * x * (1.0 - x)]
            })
            .collect();
        let mut c = Coverage::default();
        c.pass_ended(0, Side::Port, &LINE, &bowed);
        let bow = c.report()[0].bow_m.expect("a bow");
        // 2 m at the middle against the chord between the end bins' centres (2.5 m in, where
        // the rope already lies 0.2 m out).
        assert!((bow - 1.8).abs() < 0.05, "{bow}");
        assert!(c.report()[0].passed);

        let straight: Vec<[f64; 2]> = (0..400).map(|k| [k as f64 * 0.25, 0.4]).collect();
        let mut c = Coverage::default();
        c.pass_ended(0, Side::Port, &LINE, &straight);
        assert!(c.report()[0].bow_m.expect("a bow") < 1e-9);
        // Too few detections for a bow.
        let mut c = Coverage::default();
        c.pass_ended(0, Side::Port, &LINE, &straight[..5]);
        assert_eq!(c.report()[0].bow_m, None);
    }
}
