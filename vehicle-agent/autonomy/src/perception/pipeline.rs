//! Perception on a ping stream: detect per ping, place detections in the local frame through the
//! pose estimate, feed ropes to the tracker, collect buoys for the map, and build the map message.
//!
//! The caller supplies each ping with the pose at its time (`t_s` is a value); no clock, IO or
//! truth in here.

use super::detector::{Detection, PingDetections, SidescanConfig, SidescanDetector};
use super::error::PerceptionError;
use super::farm_map::{FarmMap, FarmMapFit, MapBuoy};
use super::projection::project;
use super::rope::{RopeLine, RopeTracker, RopeTrackerConfig};
use super::vbgmm::{fit_vbgmm, Mixture, VbgmmConfig};
use hardware::pose::PoseEstimate;
use hardware::{Side, SonarPing};
use protocol::geo::LocalFrame;

/// Rope depth in the SAM simulated farms (sam-system.md: ropes at 2.0 m).
pub const DEFAULT_ROPE_DEPTH_M: f64 = 2.0;
/// Buoys are surface floats.
pub const DEFAULT_BUOY_DEPTH_M: f64 = 0.0;

/// Everything the pipeline needs to know.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineConfig {
    pub detector: SidescanConfig,
    pub rope: RopeTrackerConfig,
    pub clustering: VbgmmConfig,
    /// Prior depth of the ropes, m.
    pub rope_depth_m: f64,
    /// Depth of the buoys' returns, m.
    pub buoy_depth_m: f64,
    /// Detections below this confidence are not placed.
    pub min_confidence: f64,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            detector: SidescanConfig::default(),
            rope: RopeTrackerConfig::default(),
            clustering: VbgmmConfig::default(),
            rope_depth_m: DEFAULT_ROPE_DEPTH_M,
            buoy_depth_m: DEFAULT_BUOY_DEPTH_M,
            min_confidence: 0.0,
        }
    }
}

/// A detection placed in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocatedDetection {
    pub t_s: f64,
    pub side: Side,
    pub detection: Detection,
    pub north_m: f64,
    pub east_m: f64,
}

/// The stateful pipeline: detector buffers, rope window, buoy detections so far.
#[derive(Debug, Clone)]
pub struct Perception {
    pub config: PipelineConfig,
    detector: SidescanDetector,
    rope: RopeTracker,
    buoys: Vec<[f64; 2]>,
}

impl Perception {
    pub fn new(config: PipelineConfig) -> Self {
        Perception {
            detector: SidescanDetector::new(config.detector.clone()),
            rope: RopeTracker::new(config.rope.clone()),
            buoys: Vec::new(),
            config,
        }
    }

    /// Process one ping taken at `t_s` with the vehicle at `pose`. The seabed depth comes from the
    /// pose's altitude when known. Returns the raw detections and those placed in the frame.
    pub fn on_ping(
        &mut self,
        t_s: f64,
        ping: &SonarPing,
        pose: &PoseEstimate,
    ) -> Result<(PingDetections, Vec<LocatedDetection>), PerceptionError> {
        let found = self.detector.detect(ping)?;
        let seabed = pose.altitude_m.map(|a| pose.depth_m + a);
        let mut placed = Vec::new();
        for (d, depth) in [
            (found.rope, self.config.rope_depth_m),
            (found.buoy, self.config.buoy_depth_m),
        ] {
            let Some(d) = d else { continue };
            if d.confidence < self.config.min_confidence {
                continue;
            }
            if let Some((north_m, east_m)) = project(&d, ping.side, pose, depth, seabed) {
                placed.push(LocatedDetection {
                    t_s,
                    side: ping.side,
                    detection: d,
                    north_m,
                    east_m,
                });
            }
        }
        for p in &placed {
            match p.detection.kind {
                super::detector::DetectionKind::Rope => self.rope.push(p.north_m, p.east_m),
                super::detector::DetectionKind::Buoy => self.buoys.push([p.north_m, p.east_m]),
                super::detector::DetectionKind::Nadir => {}
            }
        }
        Ok((found, placed))
    }

    /// The current rope line, once enough rope detections are in the window.
    pub fn rope_fit(&self) -> Option<RopeLine> {
        self.rope.fit()
    }

    /// Forget the rope window (switching to another rope).
    pub fn reset_rope(&mut self) {
        self.rope.clear();
    }

    /// Buoy detections placed so far.
    pub fn buoy_detections(&self) -> &[[f64; 2]] {
        &self.buoys
    }

    /// Cluster the buoy detections into at most `max_buoys` buoys.
    pub fn buoy_map(&self, max_buoys: usize) -> Result<Mixture, PerceptionError> {
        fit_vbgmm(&self.buoys, max_buoys, &self.config.clustering)
    }
}

/// Fit the farm's lines through a mixture's buoys.
pub fn farm_lines(
    mixture: &Mixture,
    prior_heading_rad: f64,
    tolerance_rad: f64,
    expected_lines: usize,
) -> Result<FarmMapFit, PerceptionError> {
    let buoys: Vec<MapBuoy> = mixture.components.iter().map(MapBuoy::from).collect();
    FarmMap::fit(&buoys, prior_heading_rad, tolerance_rad, expected_lines)
}

fn map_point(frame: &LocalFrame, p: [f64; 2]) -> protocol::MapPoint {
    let (lat, lon) = frame.to_geo(p[0], p[1]);
    protocol::MapPoint {
        lat,
        lon,
        north_m: p[0],
        east_m: p[1],
    }
}

/// The `kelpie/v/{id}/map` message for what has been mapped.
pub fn map_message(
    frame: &LocalFrame,
    vehicle_id: &str,
    time_unix_s: f64,
    mixture: &Mixture,
    lines: Option<&FarmMapFit>,
    rope: Option<&RopeLine>,
) -> protocol::FarmMap {
    let buoys = mixture
        .components
        .iter()
        .enumerate()
        .map(|(id, c)| {
            let (lat, lon) = frame.to_geo(c.mean[0], c.mean[1]);
            protocol::BuoyEstimate {
                id,
                lat,
                lon,
                north_m: c.mean[0],
                east_m: c.mean[1],
                cov_ne_m2: c.mean_covariance(),
                count: c.count.round().max(0.0) as usize,
                // The mixture keeps no times.
                last_seen_unix_s: None,
            }
        })
        .collect();
    let lines = lines
        .map(|f| {
            f.lines
                .iter()
                .enumerate()
                .map(|(id, l)| protocol::LineEstimate {
                    id,
                    start: map_point(frame, l.start),
                    end: map_point(frame, l.end),
                    heading_deg: l.heading_rad.to_degrees().rem_euclid(360.0),
                    lateral_std_m: l.lateral_std_m,
                    buoy_ids: l.buoy_ids.clone(),
                })
                .collect()
        })
        .unwrap_or_default();
    let rope_fit = rope.map(|r| protocol::RopeFit {
        start: map_point(frame, r.start),
        end: map_point(frame, r.end),
        inlier_ratio: r.inlier_ratio,
        detections: r.n,
    });
    protocol::FarmMap {
        vehicle_id: vehicle_id.to_string(),
        time_unix_s,
        buoys,
        lines,
        rope_fit,
        coverage: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::synth::buoy_set;

    #[test]
    fn a_pass_along_a_rope_gives_a_rope_fit_at_the_right_offset() {
        // Vehicle heading north at 1 m depth along east = 0; a rope at 2 m depth, east = +6 m.
        // Slant = sqrt(6^2 + 1^2); sonar 50 m over 1000 samples.
        let mut p = Perception::new(PipelineConfig::default());
        let res = 0.05;
        let slant = (36.0f64 + 1.0).sqrt();
        for i in 0..40 {
            let idx = (slant / res).round() as usize;
            let mut samples = vec![0.05f32; 1000];
            for s in samples.iter_mut().skip(700) {
                *s = 0.6;
            }
            samples[idx] = 0.9;
            samples[idx + 1] = 0.9;
            let pose = PoseEstimate {
                north_m: i as f64 * 0.5,
                depth_m: 1.0,
                altitude_m: Some(14.0),
                ..Default::default()
            };
            let ping = SonarPing {
                side: Side::Starboard,
                range_m: 50.0,
                samples,
            };
            let (_, placed) = p.on_ping(i as f64 * 0.2, &ping, &pose).unwrap();
            assert_eq!(placed.len(), 1);
        }
        let fit = p.rope_fit().unwrap();
        assert!(
            fit.heading_rad().abs() < 1e-6
                || (fit.heading_rad().abs() - std::f64::consts::PI).abs() < 1e-6
        );
        assert!((fit.point[1] - 6.0).abs() < 0.1, "{:?}", fit.point);
    }

    #[test]
    fn map_message_carries_buoys_lines_and_geo_positions() {
        let set = buoy_set(1, 400);
        let cfg = VbgmmConfig::default();
        let mix = fit_vbgmm(&set.points, 8, &cfg).unwrap();
        let lines = farm_lines(&mix, 0.0, 0.1, 2).unwrap();
        assert_eq!(lines.lines.len(), 2);
        assert!(lines.lines.iter().all(|l| l.buoy_ids.len() == 4));
        let frame = LocalFrame::new(58.249721, 11.44624);
        let msg = map_message(&frame, "sam1", 1.0, &mix, Some(&lines), None);
        assert_eq!(msg.buoys.len(), 8);
        assert_eq!(msg.lines.len(), 2);
        assert!(msg.buoys.iter().all(|b| (b.lat - 58.25).abs() < 0.01));
    }
}
