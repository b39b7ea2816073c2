//! The sidescan chain on board: detect in each ping, project detections through the navigation
//! estimate, collect buoy positions for the map and gated rope positions for the rope tracker.
//! It sees pings and the estimate only, never the simulator's truth.

use std::collections::VecDeque;

use crate::perception::{
    project, PingDetections, RopeLine, RopeTracker, RopeTrackerConfig, SidescanConfig,
    SidescanDetector, SidescanTracker, TrackedPing, TrackerConfig,
};
use hardware::pose::PoseEstimate;
use hardware::{Side, SonarPing};

/// Which sidescan detector the brain runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DetectorKind {
    /// The per-ping change-point detector (`perception::detector`).
    #[default]
    PerPing,
    /// The waterfall tracker (`perception::tracker`): every ping decided `lag_pings` pings
    /// late and placed with the pose of its own ping.
    Tracker,
}

impl DetectorKind {
    /// The least rope contrast the brain takes from this detector, on the detector's own scale.
    pub fn rope_min_ratio(self) -> f64 {
        match self {
            DetectorKind::PerPing => ROPE_MIN_RATIO,
            DetectorKind::Tracker => TRACKER_ROPE_MIN_RATIO,
        }
    }

    /// The baseline of the line's own direction that a pass's rope fits are steadied with (see
    /// `RopeLine::steadied`), m; 0 keeps each fit's own direction. The tracker decides each ping
    /// 30 pings (3 m) late, so its fits end metres behind the vehicle, and a few metres' fit
    /// extrapolated that far along a wavering rope swung the vehicle across its standoff; the
    /// per-ping detector's fits reach the vehicle and follow the rope's waver as they should.
    pub fn fit_steadying_m(self) -> f64 {
        match self {
            DetectorKind::PerPing => 0.0,
            DetectorKind::Tracker => TRACKER_FIT_STEADYING_M,
        }
    }

    /// The least buoy contrast the brain maps from this detector (the per-ping detector's own
    /// threshold is enough for it).
    pub fn buoy_min_ratio(self) -> f64 {
        match self {
            DetectorKind::PerPing => 0.0,
            DetectorKind::Tracker => TRACKER_BUOY_MIN_RATIO,
        }
    }
}

/// Most buoy detections kept (a long mission cannot grow without bound).
pub const MAX_BUOY_POINTS: usize = 20_000;

/// Rope detections used on board (survey and following) need this signal-change ratio. The
/// detector admits anything above 1.55 (the original's threshold); in simulated circuits
/// clutter stayed below 2 (90 % of 1500 detections) and ropes were mostly above 4, and clutter
/// at a steady range lines up into a false rope parallel to the track.
pub const ROPE_MIN_RATIO: f64 = 3.0;

/// The same for the waterfall tracker, whose ratio is the rope's 3-sample peak over its flanks:
/// SAM's real rope stands 1.48-1.77x above them, and the track itself, not one ping's contrast,
/// is the evidence against clutter.
pub const TRACKER_ROPE_MIN_RATIO: f64 = 1.2;

/// See [`DetectorKind::fit_steadying_m`]: a fit this long keeps half of its turn from the
/// line's direction, m.
pub const TRACKER_FIT_STEADYING_M: f64 = 10.0;

/// Buoy blobs from the waterfall tracker need this contrast to be mapped. On the calibrated
/// sonar's Kristineberg and commercial circuits, blobs within 3 m of a true buoy spread over
/// 1.6-2.8 and those elsewhere (speckle, kelp) lay at 1.6-1.8 (over 90 % of them).
pub const TRACKER_BUOY_MIN_RATIO: f64 = 1.8;

/// Where rope detections are expected: the rope's line and the side of the vehicle it is on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeWatch {
    pub start: [f64; 2],
    pub end: [f64; 2],
    /// The side of the vehicle the rope should be on; `None` takes both (with a wrong prior or a
    /// drifted estimate the vehicle may start on the rope's other side).
    pub side: Option<Side>,
    pub depth_m: f64,
    /// Detections farther than this from the expected line are dropped, m.
    pub gate_m: f64,
}

/// The sidescan pipeline's state.
#[derive(Debug, Clone)]
pub struct Sidescan {
    kind: DetectorKind,
    detector: SidescanDetector,
    /// The waterfall tracker, when it runs instead of the per-ping detector.
    tracker: Option<SidescanTracker>,
    /// Per side (port, starboard): (ping number, pose, rope epoch) of the pings the tracker has
    /// not decided.
    held: [VecDeque<(u64, PoseEstimate, u64)>; 2],
    /// Bumped each time the rope is cleared: a ping from before (the turn onto a pass) is not
    /// this rope's, however late the tracker decides it.
    rope_epoch: u64,
    decided: Vec<TrackedPing>,
    buoys: Vec<[f64; 2]>,
    /// Signal-change ratio of each buoy detection (same order as `buoys`).
    buoy_ratios: Vec<f64>,
    rope: RopeTracker,
    /// Collect buoy detections.
    pub collect_buoys: bool,
    /// Feed rope detections near this line to the tracker.
    pub rope_watch: Option<RopeWatch>,
    /// Keep every rope detection, projected at this rope depth, for the survey's farm map.
    pub survey_rope_depth_m: Option<f64>,
    /// Rope detections (survey and following) need at least this signal-change ratio (see
    /// [`ROPE_MIN_RATIO`]).
    pub rope_min_ratio: f64,
    /// Buoy detections need at least this contrast (see [`DetectorKind::buoy_min_ratio`]).
    pub buoy_min_ratio: f64,
    survey_ropes: Vec<[f64; 2]>,
    /// Signal-change ratio of each survey rope detection.
    survey_rope_ratios: Vec<f64>,
    pings: u64,
    rope_hits: u64,
    /// Accepted rope detections, for after-action review (bounded).
    rope_log: Vec<[f64; 2]>,
    /// Accepted rope detections since the rope was last cleared (one pass), bounded.
    pass_ropes: Vec<[f64; 2]>,
    /// Where the vehicle was (north, east) when it took the ping of each of `pass_ropes`: the
    /// tracker decides a ping `lag_pings` later, when the vehicle has moved on.
    pass_rope_origins: Vec<[f64; 2]>,
}

impl Default for Sidescan {
    fn default() -> Self {
        Self::new()
    }
}

impl Sidescan {
    pub fn new() -> Self {
        Self::with_detector(DetectorKind::PerPing)
    }

    /// The pipeline running `kind`.
    pub fn with_detector(kind: DetectorKind) -> Self {
        Self {
            kind,
            detector: SidescanDetector::new(SidescanConfig::default()),
            tracker: match kind {
                DetectorKind::PerPing => None,
                DetectorKind::Tracker => Some(SidescanTracker::new(TrackerConfig::default())),
            },
            held: [VecDeque::new(), VecDeque::new()],
            rope_epoch: 0,
            decided: Vec::new(),
            buoys: Vec::new(),
            buoy_ratios: Vec::new(),
            rope: RopeTracker::new(RopeTrackerConfig::default()),
            collect_buoys: false,
            rope_watch: None,
            survey_rope_depth_m: None,
            rope_min_ratio: kind.rope_min_ratio(),
            buoy_min_ratio: kind.buoy_min_ratio(),
            survey_ropes: Vec::new(),
            survey_rope_ratios: Vec::new(),
            pings: 0,
            rope_hits: 0,
            rope_log: Vec::new(),
            pass_ropes: Vec::new(),
            pass_rope_origins: Vec::new(),
        }
    }

    /// Process one ping taken at `pose`; a ping the detector refuses is skipped.
    /// With the tracker, the pings decided now (usually the one `lag_pings` before on this side)
    /// are placed with the pose each was taken at.
    pub fn ping(&mut self, ping: &SonarPing, pose: &PoseEstimate) {
        self.pings += 1;
        let Some(tracker) = self.tracker.as_mut() else {
            let Ok(found) = self.detector.detect(ping) else {
                return;
            };
            self.consume(&found, pose, true);
            return;
        };
        self.decided.clear();
        let Ok(seq) = tracker.push(ping, &mut self.decided) else {
            return;
        };
        self.held[side_index(ping.side)].push_back((seq, *pose, self.rope_epoch));
        let decided = std::mem::take(&mut self.decided);
        for d in &decided {
            let held = &mut self.held[side_index(d.detections.side)];
            while held.front().is_some_and(|h| h.0 < d.seq) {
                held.pop_front();
            }
            let Some((_, at, epoch)) = held.pop_front() else {
                continue;
            };
            self.consume(&d.detections, &at, epoch == self.rope_epoch);
        }
        self.decided = decided;
    }

    /// One ping's detections, found in a ping taken at `pose`; its rope feeds the rope being
    /// followed only if `this_rope` (the ping came after the rope was last cleared).
    fn consume(&mut self, found: &PingDetections, pose: &PoseEstimate, this_rope: bool) {
        let side = found.side;
        let seabed = pose.altitude_m.map(|a| a + pose.depth_m);
        if self.collect_buoys && self.buoys.len() < MAX_BUOY_POINTS {
            if let Some(d) = found.buoy.filter(|d| d.ratio >= self.buoy_min_ratio) {
                // The detection's index is already the centre of the buoy's return.
                if let Some((n, e)) = project(&d, side, pose, 0.0, seabed) {
                    self.buoys.push([n, e]);
                    self.buoy_ratios.push(d.ratio);
                }
            }
        }
        if let (Some(depth_m), Some(d)) = (self.survey_rope_depth_m, found.rope) {
            if self.survey_ropes.len() < MAX_BUOY_POINTS && d.ratio >= self.rope_min_ratio {
                if let Some((n, e)) = project(&d, side, pose, depth_m, seabed) {
                    self.survey_ropes.push([n, e]);
                    self.survey_rope_ratios.push(d.ratio);
                }
            }
        }
        if let (Some(watch), Some(d), true) = (self.rope_watch, found.rope, this_rope) {
            if watch.side.is_none_or(|s| s == side) && d.ratio >= self.rope_min_ratio {
                if let Some((n, e)) = project(&d, side, pose, watch.depth_m, seabed) {
                    if distance_to_line(watch.start, watch.end, [n, e]) <= watch.gate_m {
                        self.rope.push(n, e);
                        self.rope_hits += 1;
                        if self.rope_log.len() < MAX_BUOY_POINTS {
                            self.rope_log.push([n, e]);
                        }
                        if self.pass_ropes.len() < MAX_BUOY_POINTS {
                            self.pass_ropes.push([n, e]);
                            self.pass_rope_origins.push([pose.north_m, pose.east_m]);
                        }
                    }
                }
            }
        }
    }

    /// The detector this pipeline runs.
    pub fn detector_kind(&self) -> DetectorKind {
        self.kind
    }

    /// Buoy detections so far, local frame.
    pub fn buoy_points(&self) -> &[[f64; 2]] {
        &self.buoys
    }

    /// Rope detections of the survey, local frame.
    pub fn survey_ropes(&self) -> &[[f64; 2]] {
        &self.survey_ropes
    }

    /// Signal-change ratio of each survey rope detection, in the order of [`Self::survey_ropes`].
    pub fn survey_rope_ratios(&self) -> &[f64] {
        &self.survey_rope_ratios
    }

    /// Signal-change ratio of each buoy detection, in the order of [`Self::buoy_points`].
    pub fn buoy_ratios(&self) -> &[f64] {
        &self.buoy_ratios
    }

    /// Accepted rope detections so far (bounded), local frame.
    pub fn rope_log(&self) -> &[[f64; 2]] {
        &self.rope_log
    }

    /// The current rope fit, if enough detections agree.
    pub fn rope_fit(&self) -> Option<RopeLine> {
        self.rope.fit()
    }

    /// Rope detections held by the tracker.
    pub fn rope_detections(&self) -> usize {
        self.rope.len()
    }

    /// Rope detections accepted since the rope was last cleared, local frame.
    pub fn pass_ropes(&self) -> &[[f64; 2]] {
        &self.pass_ropes
    }

    /// Where the vehicle was when it took the ping of each of [`Self::pass_ropes`], same order.
    pub fn pass_rope_origins(&self) -> &[[f64; 2]] {
        &self.pass_rope_origins
    }

    /// Forget the rope (a new line).
    pub fn clear_rope(&mut self) {
        self.rope_epoch += 1;
        self.rope.clear();
        self.pass_ropes.clear();
        self.pass_rope_origins.clear();
    }

    /// Pings processed and rope detections accepted, for reports.
    pub fn counts(&self) -> (u64, u64) {
        (self.pings, self.rope_hits)
    }
}

/// Port 0, starboard 1.
fn side_index(side: Side) -> usize {
    usize::from(side == Side::Starboard)
}

/// Perpendicular distance from `p` to the infinite line through `a` and `b`.
pub fn distance_to_line(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dn, de) = (b[0] - a[0], b[1] - a[1]);
    let len = dn.hypot(de);
    if len < 1e-9 {
        return (p[0] - a[0]).hypot(p[1] - a[1]);
    }
    ((p[0] - a[0]) * de - (p[1] - a[1]) * dn).abs() / len
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A port ping like SAM's: speckled water, the ring-down, a faint rope (1.6x) 3 m out at
    /// sample 60 of 1000 over 50 m, the seabed from sample 250.
    fn port_ping(rng: &mut ChaCha8Rng) -> SonarPing {
        let samples = (0..1000)
            .map(|j| {
                let mut v = 44.0 * (1.0 + 0.33 * (rng.random::<f64>() - 0.5));
                v *= 1.0 + 3.5 * (-(j as f64) / 6.0).exp();
                if (59..=61).contains(&j) {
                    v *= 1.6;
                }
                if j >= 250 {
                    v *= 1.5;
                }
                v as f32
            })
            .collect();
        SonarPing {
            side: Side::Port,
            range_m: 50.0,
            samples,
        }
    }

    #[test]
    fn the_trackers_late_ropes_carry_where_the_vehicle_took_their_ping() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut sss = Sidescan::with_detector(DetectorKind::Tracker);
        // Heading north at 0.1 m a ping, the rope 3 m to port (west), level with the sonar.
        sss.rope_watch = Some(RopeWatch {
            start: [0.0, -3.0],
            end: [100.0, -3.0],
            side: Some(Side::Port),
            depth_m: 1.0,
            gate_m: 2.0,
        });
        let mut pose = PoseEstimate {
            depth_m: 1.0,
            ..PoseEstimate::default()
        };
        for t in 0..200 {
            pose.north_m = 0.1 * t as f64;
            sss.ping(&port_ping(&mut rng), &pose);
        }
        let (ropes, origins) = (sss.pass_ropes(), sss.pass_rope_origins());
        assert!(ropes.len() >= 150, "{} ropes of 170 decided", ropes.len());
        assert_eq!(ropes.len(), origins.len());
        for (rope, from) in ropes.iter().zip(origins) {
            // Abeam of the ping that saw it, 3 m to port.
            assert!((rope[0] - from[0]).abs() < 1e-9, "{rope:?} from {from:?}");
            assert!(
                (from[1] - rope[1] - 3.0).abs() < 0.1,
                "{rope:?} from {from:?}"
            );
        }
        // The last decided ping is the tracker's lag behind the vehicle.
        let last = origins.last().expect("a rope");
        let lag = crate::perception::TrackerConfig::default().lag_pings;
        assert!(pose.north_m - last[0] >= 0.1 * (lag - 1) as f64 - 1e-9);
        sss.clear_rope();
        assert!(sss.pass_rope_origins().is_empty());
    }
}
