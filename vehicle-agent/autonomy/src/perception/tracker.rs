//! The on-board sidescan detector: per side, the seabed's first return and the rope followed as
//! tracks in range across pings (fixed-lag best paths) and buoys as blobs, every ping decided
//! `lag_pings` pings after it arrived, from each ping's own statistics.
//!
//! Streaming with bounded memory and latency; no clock, IO or truth. The caller keeps what it
//! needs of each ping's context (its pose) for `lag_pings` pings to place the late decisions.

use super::buoy_blob::{BuoyBlob, BuoyBlobConfig, BuoyBlobDetector};
use super::detector::{Detection, DetectionKind, PingDetections};
use super::error::PerceptionError;
use super::fixed_lag::{FixedLagTrack, LagDecision};
use super::robust::{mean3, prefix_sums};
use super::rope_range::{peak_ratio, rope_emission, RopeRangeConfig};
use super::seabed::{seabed_emission, seabed_ratio, SeabedConfig};
use hardware::{Side, SonarPing};

/// Everything the tracker is configured with: one sonar's calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerConfig {
    /// Pings from a ping's arrival to its decision; the buoy window's half-length too.
    pub lag_pings: usize,
    pub seabed: SeabedConfig,
    pub rope: RopeRangeConfig,
    pub buoy: BuoyBlobConfig,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self::sam_deepvision()
    }
}

/// Decision lag, pings: a buoy's 11-20 pings plus its neighbourhood on each side (SAM's real
/// sidescan); 3 s at the simulator's 10 Hz.
pub const DEFAULT_LAG_PINGS: usize = 30;

impl TrackerConfig {
    /// SAM's DeepVision sidescan (1000 samples a side), calibrated on the real recording over
    /// the algae farm (testdata/sidescan/sam-algae-farm; README "Perception on real sidescan").
    pub fn sam_deepvision() -> Self {
        TrackerConfig {
            lag_pings: DEFAULT_LAG_PINGS,
            seabed: SeabedConfig::default(),
            rope: RopeRangeConfig::default(),
            buoy: BuoyBlobConfig {
                window_pings: DEFAULT_LAG_PINGS,
                ..BuoyBlobConfig::default()
            },
        }
    }

    /// Check the values a tracker cannot work with; the error names the field.
    pub fn validate(&self) -> Result<(), PerceptionError> {
        let bad = |name: &'static str, value: f64, why: &'static str| {
            Err(PerceptionError::BadConfig { name, value, why })
        };
        if self.buoy.window_pings != self.lag_pings {
            return bad(
                "buoy.window_pings",
                self.buoy.window_pings as f64,
                "must equal lag_pings (every ping is decided once, after its window)",
            );
        }
        if self.buoy.exclude_pings >= self.lag_pings {
            return bad(
                "buoy.exclude_pings",
                self.buoy.exclude_pings as f64,
                "must be less than lag_pings (the neighbourhood lies beyond it)",
            );
        }
        for (name, v) in [
            ("seabed.step_cost", self.seabed.step_cost),
            ("seabed.jump_cost", self.seabed.jump_cost),
            ("rope.step_cost", self.rope.step_cost),
            ("rope.birth_cost", self.rope.birth_cost),
            ("rope.death_cost", self.rope.death_cost),
            ("rope.outside_cost", self.rope.outside_cost),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be a finite number >= 0");
            }
        }
        for (name, v) in [
            ("rope.z_cap", self.rope.z_cap),
            ("buoy.min_contrast", self.buoy.min_contrast),
            ("buoy.min_z", self.buoy.min_z),
            ("buoy.profile_clip", self.buoy.profile_clip),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, "must be a finite number > 0");
            }
        }
        if !(self.buoy.profile_rate > 0.0 && self.buoy.profile_rate <= 1.0) {
            return bad(
                "buoy.profile_rate",
                self.buoy.profile_rate,
                "must be in (0, 1]",
            );
        }
        if self.seabed.after_block_len == 0 || self.seabed.before_block_len == 0 {
            return bad("seabed block length", 0.0, "must be at least 1 sample");
        }
        Ok(())
    }
}

/// One ping's decision.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedPing {
    /// The ping's number on its side, from 0 (as [`SidescanTracker::push`] returned it).
    pub seq: u64,
    /// Seabed, rope and buoy (its peak) found in it.
    pub detections: PingDetections,
    /// The buoy's extent, when there is one.
    pub buoy_blob: Option<BuoyBlob>,
}

/// A ping waiting for its decision.
#[derive(Debug, Clone)]
struct Held {
    seq: u64,
    resolution_m: f64,
    samples: Vec<f64>,
}

/// One side's tracker.
#[derive(Debug, Clone)]
struct SideTracker {
    side: Side,
    cfg: TrackerConfig,
    bins: usize,
    /// Seq of the first ping since the last reset.
    first_seq: u64,
    seabed: FixedLagTrack,
    rope: FixedLagTrack,
    buoys: BuoyBlobDetector,
    held: std::collections::VecDeque<Held>,
    spare: Vec<Vec<f64>>,
    prefix: Vec<f64>,
    m3: Vec<f64>,
    emission: Vec<f64>,
    ratios: Vec<f64>,
    scratch: Vec<f64>,
}

impl SideTracker {
    fn new(side: Side, cfg: TrackerConfig) -> Self {
        SideTracker {
            side,
            cfg,
            bins: 0,
            first_seq: 0,
            seabed: FixedLagTrack::new(cfg.seabed.track(cfg.lag_pings), 0),
            rope: FixedLagTrack::new(cfg.rope.track(cfg.lag_pings), 0),
            buoys: BuoyBlobDetector::new(cfg.buoy, 0),
            held: std::collections::VecDeque::new(),
            spare: Vec::new(),
            prefix: Vec::new(),
            m3: Vec::new(),
            emission: Vec::new(),
            ratios: Vec::new(),
            scratch: Vec::new(),
        }
    }

    /// Start over for pings of `bins` samples, the next being number `seq`.
    fn restart(&mut self, bins: usize, seq: u64) {
        let c = self.cfg;
        self.bins = bins;
        self.first_seq = seq;
        self.seabed = FixedLagTrack::new(c.seabed.track(c.lag_pings), bins);
        self.rope = FixedLagTrack::new(c.rope.track(c.lag_pings), bins);
        self.buoys = BuoyBlobDetector::new(c.buoy, bins);
        for h in self.held.drain(..) {
            self.spare.push(h.samples);
        }
    }

    fn push(&mut self, seq: u64, samples: &[f64], resolution_m: f64, out: &mut Vec<TrackedPing>) {
        if samples.len() != self.bins || self.held.is_empty() && self.seabed.pushed() == 0 {
            self.flush(out);
            self.restart(samples.len(), seq);
        }
        prefix_sums(samples, &mut self.prefix);
        mean3(samples, &mut self.m3);
        seabed_emission(
            &self.prefix,
            &self.cfg.seabed,
            &mut self.scratch,
            &mut self.emission,
        );
        let seabed = self.seabed.push(&self.emission);
        let seabed_now = self.seabed.current();
        rope_emission(
            &self.prefix,
            &self.m3,
            seabed_now,
            &self.cfg.rope,
            &mut self.ratios,
            &mut self.scratch,
            &mut self.emission,
        );
        let rope = self.rope.push(&self.emission);
        let buoy = self.buoys.push(&self.prefix, &self.m3, seabed_now);
        let mut kept = self.spare.pop().unwrap_or_default();
        kept.clear();
        kept.extend_from_slice(samples);
        self.held.push_back(Held {
            seq,
            resolution_m,
            samples: kept,
        });
        if let (Some(s), Some(r)) = (seabed, rope) {
            let b = buoy.filter(|b| b.ping == s.ping);
            self.decide(s, r, b, out);
        }
    }

    /// Decide every ping still held (end of the recording, or pings of a new length coming).
    fn flush(&mut self, out: &mut Vec<TrackedPing>) {
        let seabed = self.seabed.flush();
        let rope = self.rope.flush();
        let buoys = self.buoys.flush();
        for ((s, r), (p, b)) in seabed.into_iter().zip(rope).zip(buoys) {
            debug_assert!(s.ping == r.ping && r.ping == p);
            self.decide(s, r, b, out);
        }
        for h in self.held.drain(..) {
            self.spare.push(h.samples);
        }
    }

    /// The held ping `seabed.ping` decided: its detections measured on its own samples.
    fn decide(
        &mut self,
        seabed: LagDecision,
        rope: LagDecision,
        buoy: Option<BuoyBlob>,
        out: &mut Vec<TrackedPing>,
    ) {
        let seq = self.first_seq + seabed.ping;
        while self.held.front().is_some_and(|h| h.seq < seq) {
            if let Some(h) = self.held.pop_front() {
                self.spare.push(h.samples);
            }
        }
        let Some(h) = self.held.pop_front() else {
            return;
        };
        prefix_sums(&h.samples, &mut self.prefix);
        let make = |kind, index: usize, ratio: f64| Detection {
            kind,
            index,
            slant_range_m: index as f64 * h.resolution_m,
            ratio,
            confidence: confidence(ratio),
        };
        // A seabed is reported only where its score could be measured (a ping too short for
        // the blocks has none).
        let nadir = seabed.state.and_then(|j| {
            seabed_ratio(&self.prefix, &self.cfg.seabed, j)
                .map(|ratio| make(DetectionKind::Nadir, j, ratio))
        });
        let rope = rope.state.map(|j| {
            let n = h.samples.len();
            let (a, b) = (j.saturating_sub(1), (j + 2).min(n));
            let peak = h.samples[a..b].iter().sum::<f64>() / (b - a) as f64;
            make(
                DetectionKind::Rope,
                j,
                peak_ratio(&self.prefix, peak, j, &self.cfg.rope),
            )
        });
        let buoy_detection = buoy.map(|b| make(DetectionKind::Buoy, b.index, b.contrast));
        out.push(TrackedPing {
            seq: h.seq,
            detections: PingDetections {
                side: self.side,
                nadir,
                rope,
                buoy: buoy_detection,
            },
            buoy_blob: buoy.map(|b| BuoyBlob {
                ping: h.seq,
                first_ping: b.first_ping + self.first_seq,
                last_ping: b.last_ping + self.first_seq,
                ..b
            }),
        });
        self.spare.push(h.samples);
    }
}

/// Confidence from a contrast: 0 at none, towards 1 for strong contrast (1 - 1/ratio).
fn confidence(ratio: f64) -> f64 {
    if ratio.is_finite() && ratio > 1.0 {
        1.0 - 1.0 / ratio
    } else {
        0.0
    }
}

/// The tracker of both sides of one sidescan.
#[derive(Debug, Clone)]
pub struct SidescanTracker {
    cfg: TrackerConfig,
    port: SideTracker,
    starboard: SideTracker,
    next_seq: [u64; 2],
    samples: Vec<f64>,
}

impl Default for SidescanTracker {
    fn default() -> Self {
        Self::new(TrackerConfig::default())
    }
}

impl SidescanTracker {
    /// A tracker with `cfg` (see [`TrackerConfig::validate`]; an invalid one is refused by
    /// [`Self::try_new`]).
    pub fn new(cfg: TrackerConfig) -> Self {
        SidescanTracker {
            cfg,
            port: SideTracker::new(Side::Port, cfg),
            starboard: SideTracker::new(Side::Starboard, cfg),
            next_seq: [0, 0],
            samples: Vec::new(),
        }
    }

    /// A tracker, or the configuration's first invalid field.
    pub fn try_new(cfg: TrackerConfig) -> Result<Self, PerceptionError> {
        cfg.validate()?;
        Ok(Self::new(cfg))
    }

    /// Its configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.cfg
    }

    /// Pings from arrival to decision.
    pub fn lag_pings(&self) -> usize {
        self.cfg.lag_pings
    }

    /// Add one ping; decisions that became due (usually the ping `lag_pings` before it on the
    /// same side; all held pings of a side whose ping length changed) are appended to `out`.
    /// Returns the ping's number on its side. A malformed ping is refused and changes nothing.
    pub fn push(
        &mut self,
        ping: &SonarPing,
        out: &mut Vec<TrackedPing>,
    ) -> Result<u64, PerceptionError> {
        if !(ping.range_m.is_finite() && ping.range_m > 0.0) {
            return Err(PerceptionError::BadRange {
                range_m: ping.range_m,
            });
        }
        if ping.samples.is_empty() {
            return Err(PerceptionError::EmptySignal);
        }
        if let Some(index) = ping.samples.iter().position(|v| !v.is_finite()) {
            return Err(PerceptionError::NonFiniteSample {
                index,
                value: f64::from(ping.samples[index]),
            });
        }
        self.samples.clear();
        self.samples
            .extend(ping.samples.iter().map(|&v| f64::from(v)));
        let k = usize::from(ping.side == Side::Starboard);
        let seq = self.next_seq[k];
        self.next_seq[k] += 1;
        let side = match ping.side {
            Side::Port => &mut self.port,
            Side::Starboard => &mut self.starboard,
        };
        side.push(seq, &self.samples, ping.resolution_m(), out);
        Ok(seq)
    }

    /// Decide every held ping of both sides (the end of a recording), port first.
    pub fn flush(&mut self, out: &mut Vec<TrackedPing>) {
        self.port.flush(out);
        self.starboard.flush(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A real-like waterfall side: water 44 with speckle, ring-down, a faint rope (1.6x, 3
    /// samples) wandering about 60, a buoy on it, the seabed at ~250 with a slow slope.
    fn ping(rng: &mut ChaCha8Rng, t: usize) -> Vec<f32> {
        let rope = 60 + (t / 40) % 3;
        let seabed = 250 + t / 20;
        (0..1000)
            .map(|j| {
                let mut v = 44.0 * (1.0 + 0.33 * (rng.random::<f64>() - 0.5));
                v *= 1.0 + 3.5 * (-(j as f64) / 6.0).exp();
                if (rope - 1..=rope + 1).contains(&j) {
                    v *= 1.6;
                }
                if (100..114).contains(&t) && (54..66).contains(&j) {
                    v *= 2.2;
                }
                if j >= seabed {
                    v *= 1.5;
                }
                v as f32
            })
            .collect()
    }

    #[test]
    fn seabed_rope_and_buoy_are_decided_for_every_ping_in_order() {
        for seed in 0..3 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut tr = SidescanTracker::default();
            let mut out = Vec::new();
            for t in 0..200 {
                let p = SonarPing {
                    side: Side::Port,
                    range_m: 50.0,
                    samples: ping(&mut rng, t),
                };
                assert_eq!(tr.push(&p, &mut out).unwrap(), t as u64);
                if t >= DEFAULT_LAG_PINGS {
                    assert_eq!(
                        out.last().map(|d| d.seq),
                        Some((t - DEFAULT_LAG_PINGS) as u64)
                    );
                }
            }
            tr.flush(&mut out);
            assert_eq!(
                out.iter().map(|d| d.seq).collect::<Vec<_>>(),
                (0..200).collect::<Vec<_>>()
            );
            let mut ropes = 0;
            for d in &out {
                let t = d.seq as usize;
                let n = d.detections.nadir.expect("seabed");
                assert!(
                    n.index.abs_diff(250 + t / 20) <= 3,
                    "seed {seed} ping {t}: {n:?}"
                );
                if let Some(r) = d.detections.rope {
                    assert!(r.index.abs_diff(60 + (t / 40) % 3) <= 2, "ping {t}: {r:?}");
                    ropes += 1;
                }
            }
            assert!(ropes >= 190, "seed {seed}: rope in {ropes} of 200 pings");
            let buoys: Vec<_> = out.iter().filter_map(|d| d.buoy_blob).collect();
            assert_eq!(buoys.len(), 1, "seed {seed}: {buoys:?}");
            assert!((100..114).contains(&buoys[0].ping), "{buoys:?}");
        }
    }

    #[test]
    fn malformed_pings_are_refused_and_change_nothing() {
        let mut tr = SidescanTracker::default();
        let mut out = Vec::new();
        let bad = [
            SonarPing {
                side: Side::Port,
                range_m: 50.0,
                samples: vec![],
            },
            SonarPing {
                side: Side::Port,
                range_m: 0.0,
                samples: vec![1.0; 10],
            },
            SonarPing {
                side: Side::Port,
                range_m: 50.0,
                samples: vec![1.0, f32::NAN],
            },
        ];
        assert_eq!(
            tr.push(&bad[0], &mut out),
            Err(PerceptionError::EmptySignal)
        );
        assert!(matches!(
            tr.push(&bad[1], &mut out),
            Err(PerceptionError::BadRange { .. })
        ));
        assert!(matches!(
            tr.push(&bad[2], &mut out),
            Err(PerceptionError::NonFiniteSample { index: 1, .. })
        ));
        let ok = SonarPing {
            side: Side::Port,
            range_m: 50.0,
            samples: vec![1.0; 10],
        };
        assert_eq!(tr.push(&ok, &mut out), Ok(0));
        tr.flush(&mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn a_change_of_ping_length_decides_the_held_pings_first() {
        let mut tr = SidescanTracker::default();
        let mut out = Vec::new();
        for n in [300usize, 300, 300, 500, 500] {
            let p = SonarPing {
                side: Side::Starboard,
                range_m: 30.0,
                samples: vec![2.0; n],
            };
            tr.push(&p, &mut out).unwrap();
        }
        assert_eq!(out.iter().map(|d| d.seq).collect::<Vec<_>>(), vec![0, 1, 2]);
        tr.flush(&mut out);
        assert_eq!(out.len(), 5);
    }

    #[test]
    fn an_invalid_configuration_is_named() {
        let mut c = TrackerConfig::default();
        c.buoy.window_pings = 3;
        assert!(matches!(
            SidescanTracker::try_new(c),
            Err(PerceptionError::BadConfig {
                name: "buoy.window_pings",
                ..
            })
        ));
        let mut c = TrackerConfig::default();
        c.rope.birth_cost = f64::NAN;
        assert!(matches!(
            SidescanTracker::try_new(c),
            Err(PerceptionError::BadConfig {
                name: "rope.birth_cost",
                ..
            })
        ));
    }
}
