//! What the sidescan chain placed, kept for the shore: each new rope or buoy detection with its
//! side, position and time (a bounded outbox the shell drains), and when each mapped buoy was
//! last seen. Reads the chain's own lists after each ping; never changes what perception does.

use std::collections::VecDeque;

use protocol::{DetectionKind, Side};

use super::perceive::Sidescan;
use crate::perception::MapBuoy;
use hardware::pose::PoseEstimate;

/// Detections held for a shell that has not drained them; the oldest go first (the shore's
/// stream is droppable, the farm map is the record).
pub const MAX_PENDING_DETECTIONS: usize = 2_000;
/// A detection is on a mapped buoy within this many of the buoy's sigmas ...
const BUOY_GATE_SIGMAS: f64 = 3.0;
/// ... and never tighter than this, m (a buoy is about 0.8 m across).
const MIN_BUOY_GATE_M: f64 = 1.0;

/// A detection in the local frame at vehicle time `t_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    pub kind: DetectionKind,
    pub side: Side,
    pub north_m: f64,
    pub east_m: f64,
    pub t_s: f64,
    /// Slant range from the sonar, m (where it shows on the waterfall).
    pub slant_range_m: f64,
}

/// How long the chain's lists were before a ping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChainCounts {
    buoys: usize,
    survey_ropes: usize,
    pass_ropes: usize,
}

impl ChainCounts {
    /// The lengths of `sss`'s lists now.
    pub fn of(sss: &Sidescan) -> Self {
        Self {
            buoys: sss.buoy_points().len(),
            survey_ropes: sss.survey_ropes().len(),
            pass_ropes: sss.pass_ropes().len(),
        }
    }
}

/// The shore's record of the sidescan's detections.
#[derive(Debug, Clone, Default)]
pub struct DetectionLog {
    pending: VecDeque<Sighting>,
    /// Time of each of the chain's buoy detections, in its order.
    buoy_times_s: Vec<f64>,
    /// The mapped buoys the last-seen times belong to, and how many detections were looked at.
    seen_for: Vec<MapBuoy>,
    seen_scanned: usize,
    last_seen_s: Vec<Option<f64>>,
}

impl DetectionLog {
    pub fn new() -> Self {
        Self::default()
    }

    /// After `sss` processed a ping on `side` at `t_s` from `pose`: the detections it added since
    /// `before`, kept for the shore and returned.
    pub fn note_ping(
        &mut self,
        t_s: f64,
        side: Side,
        pose: &PoseEstimate,
        before: ChainCounts,
        sss: &Sidescan,
    ) -> Vec<Sighting> {
        // A new run starts a fresh chain: the times follow its list.
        self.buoy_times_s.resize(before.buoys, f64::NAN);
        let mut found = Vec::new();
        let mut add = |kind, p: &[f64; 2], object_depth_m: f64| {
            let horizontal = (p[0] - pose.north_m).hypot(p[1] - pose.east_m);
            found.push(Sighting {
                kind,
                side,
                north_m: p[0],
                east_m: p[1],
                t_s,
                slant_range_m: horizontal.hypot(object_depth_m - pose.depth_m),
            });
        };
        for p in sss.buoy_points().iter().skip(before.buoys) {
            add(DetectionKind::Buoy, p, 0.0);
            self.buoy_times_s.push(t_s);
        }
        let survey_depth = sss.survey_rope_depth_m.unwrap_or(0.0);
        for p in sss.survey_ropes().iter().skip(before.survey_ropes) {
            add(DetectionKind::Rope, p, survey_depth);
        }
        let pass_depth = sss.rope_watch.map_or(0.0, |w| w.depth_m);
        for p in sss.pass_ropes().iter().skip(before.pass_ropes) {
            add(DetectionKind::Rope, p, pass_depth);
        }
        for s in &found {
            self.keep(*s);
        }
        found
    }

    fn keep(&mut self, sighting: Sighting) {
        if self.pending.len() >= MAX_PENDING_DETECTIONS {
            self.pending.pop_front();
        }
        self.pending.push_back(sighting);
    }

    /// Up to `max` of the oldest detections not yet handed out.
    pub fn drain(&mut self, max: usize) -> Vec<Sighting> {
        let n = max.min(self.pending.len());
        self.pending.drain(..n).collect()
    }

    /// Bring the last-seen times up to date for `buoys` over the chain's buoy detections
    /// `points` (in the order the chain keeps them); a changed map is looked at afresh.
    pub fn refresh_last_seen(&mut self, buoys: &[MapBuoy], points: &[[f64; 2]]) {
        if self.seen_for.as_slice() != buoys || points.len() < self.seen_scanned {
            self.seen_for = buoys.to_vec();
            self.seen_scanned = 0;
            self.last_seen_s = vec![None; buoys.len()];
        }
        for (k, p) in points.iter().enumerate().skip(self.seen_scanned) {
            let Some(t) = self.buoy_times_s.get(k).copied().filter(|t| t.is_finite()) else {
                continue;
            };
            let nearest = buoys
                .iter()
                .enumerate()
                .map(|(i, b)| (i, (p[0] - b.north_m).hypot(p[1] - b.east_m), b.std_m))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, d, std_m)) = nearest {
                if d <= (BUOY_GATE_SIGMAS * std_m).max(MIN_BUOY_GATE_M) {
                    self.last_seen_s[i] = Some(self.last_seen_s[i].map_or(t, |s: f64| s.max(t)));
                }
            }
        }
        self.seen_scanned = points.len();
    }

    /// When each buoy of the map last given to [`Self::refresh_last_seen`] was last seen, s.
    pub fn last_seen_s(&self, buoy: usize) -> Option<f64> {
        self.last_seen_s.get(buoy).copied().flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn buoy(n: f64, e: f64) -> MapBuoy {
        MapBuoy {
            north_m: n,
            east_m: e,
            std_m: 0.2,
        }
    }

    #[test]
    fn last_seen_is_the_latest_detection_on_each_buoy_and_is_redone_for_a_new_map() {
        let mut log = DetectionLog::new();
        log.buoy_times_s = vec![1.0, 2.0, 3.0, 4.0];
        let points = [[0.0, 0.0], [10.0, 0.0], [0.1, 0.0], [30.0, 0.0]];
        let map = [buoy(0.0, 0.0), buoy(10.0, 0.0)];
        log.refresh_last_seen(&map, &points[..2]);
        assert_eq!(log.last_seen_s(0), Some(1.0));
        assert_eq!(log.last_seen_s(1), Some(2.0));
        log.refresh_last_seen(&map, &points);
        assert_eq!(
            log.last_seen_s(0),
            Some(3.0),
            "a later detection on the same buoy"
        );
        assert_eq!(log.last_seen_s(1), Some(2.0), "the far one is on neither");
        let moved = [buoy(30.0, 0.0)];
        log.refresh_last_seen(&moved, &points);
        assert_eq!(log.last_seen_s(0), Some(4.0));
        assert_eq!(log.last_seen_s(1), None);
    }

    #[test]
    fn the_outbox_is_bounded_and_drains_oldest_first() {
        let mut log = DetectionLog::new();
        for k in 0..(MAX_PENDING_DETECTIONS + 10) {
            log.keep(Sighting {
                kind: DetectionKind::Rope,
                side: Side::Port,
                north_m: 0.0,
                east_m: 0.0,
                t_s: k as f64,
                slant_range_m: 1.0,
            });
        }
        let first = log.drain(3);
        assert_eq!(
            first.iter().map(|s| s.t_s).collect::<Vec<_>>(),
            [10.0, 11.0, 12.0]
        );
        assert_eq!(log.drain(usize::MAX).len(), MAX_PENDING_DETECTIONS - 3);
        assert!(log.drain(5).is_empty());
    }
}
