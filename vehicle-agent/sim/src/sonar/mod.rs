//! Sidescan pings synthesized from geometry, one side at a time, by one of two intensity models:
//! [`ideal`] (the default: clean, high-contrast returns) or [`calibrated`] (SAM's real pings over
//! the algae farm, measured in `testdata/sidescan/sam-algae-farm`), chosen by the scenario's
//! `[sonar] model`. What is in the beam ([`echoes`]) is the same for both and costs only what
//! lies within the sonar's range.
//!
//! It reads the true farm (it is part of the simulated world) and never any autonomy state.

pub mod calibrated;
pub mod echoes;
pub mod ideal;

use super::farm::Farm;
use super::scenario::{SonarModel, SonarSpec};
use calibrated::{CalibratedModel, CalibratedParams};
use echoes::Echo;
use hardware::{Side, SonarPing};
use ideal::IdealModel;

/// Entries of the beam-pattern table over sin(depression) in [-1, 1].
const GAIN_TABLE_SIZE: usize = 1024;
/// 8-bit samples (SAM's DeepVision gives 1000 8-bit samples per side).
pub const SAMPLE_LEVELS: f32 = 255.0;

/// Constants of the beam and of the ideal intensity model.
#[derive(Debug, Clone, PartialEq)]
pub struct SonarParams {
    /// Beam axis below the horizontal, rad (typical sidescan tilt: 20-30 deg).
    pub beam_tilt_rad: f64,
    /// Gaussian half-width of the vertical beam pattern, rad (SAM's sim: 60 deg beam).
    pub beam_half_width_rad: f64,
    /// Gain far outside the main lobe (side lobes), relative.
    pub beam_floor: f64,
    /// Seabed backscatter at normal incidence in the main lobe.
    pub seabed_reflectivity: f64,
    /// Specular part of the seabed return near normal incidence (makes the nadir bright), relative
    /// to `seabed_reflectivity`.
    pub specular_strength: f64,
    /// Angular width of the specular lobe, rad from the normal.
    pub specular_width_rad: f64,
    /// Two-way loss left after the sonar's TVG: intensity falls as exp(-r / this).
    pub attenuation_length_m: f64,
    /// Mean level of the water column.
    pub water_level: f64,
    /// Gaussian noise on every sample (SAM's sim: additive noise).
    pub noise_std: f64,
    /// Multiplicative noise on every sample (SAM's sim: 0.02).
    pub multiplicative_noise: f64,
    /// Extra noise standard deviation at full rpm from motor interference.
    pub motor_noise_at_limit: f64,
    /// Period of the motor interference pattern, samples.
    pub motor_pattern_period_samples: f64,
    /// Peak return of a rope in the main lobe.
    pub rope_strength: f64,
    /// Standard deviation of a rope return's profile, m (pulse length and rope diameter).
    pub rope_return_sigma_m: f64,
    /// Backscatter of dense kelp.
    pub kelp_strength: f64,
    /// Fraction of the seabed return lost behind dense kelp.
    pub kelp_shadow: f64,
    /// Return of a surface buoy in the main lobe.
    pub buoy_strength: f64,
    /// Return of an anchor block.
    pub anchor_strength: f64,
    /// Anchor block size, m.
    pub anchor_size_m: f64,
    /// Along-track half-width of the beam footprint per metre of range (about 0.5 deg).
    pub along_track_half_angle_rad: f64,
}

impl Default for SonarParams {
    fn default() -> Self {
        SonarParams {
            beam_tilt_rad: 30f64.to_radians(),
            beam_half_width_rad: 40f64.to_radians(),
            beam_floor: 0.25,
            seabed_reflectivity: 0.5,
            specular_strength: 0.6,
            specular_width_rad: 15f64.to_radians(),
            attenuation_length_m: 60.0,
            water_level: 0.02,
            noise_std: 0.008,
            multiplicative_noise: 0.02,
            motor_noise_at_limit: 0.03,
            motor_pattern_period_samples: 37.0,
            rope_strength: 0.8,
            rope_return_sigma_m: 0.04,
            kelp_strength: 0.12,
            kelp_shadow: 0.3,
            buoy_strength: 1.0,
            anchor_strength: 0.9,
            anchor_size_m: 0.5,
            along_track_half_angle_rad: 0.5f64.to_radians(),
        }
    }
}

/// Where the sonar is and what is around it, for one ping.
#[derive(Debug, Clone, Copy)]
pub struct PingGeometry<'a> {
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
    pub heading_rad: f64,
    /// Seabed depth straight below the sonar.
    pub seabed_depth_m: f64,
    /// Seabed gradient (depth gained per metre north, per metre east).
    pub seabed_gradient: (f64, f64),
    /// Propeller speed (motor interference).
    pub rpm: f64,
    pub farm: &'a Farm,
}

/// The seabed as one side's ping meets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeabedGeometry {
    pub altitude_m: f64,
    /// Seabed slope across track toward this side (depth gained per metre).
    pub slope: f64,
    /// Distance to the seabed along its normal, m.
    pub foot_m: f64,
    /// Slant range of the first bottom return on this side, m.
    pub first_return_m: f64,
}

/// The vertical beam pattern, tabulated over sin(depression).
#[derive(Debug, Clone, Copy)]
pub struct BeamPattern<'a> {
    table: &'a [f32],
}

impl BeamPattern<'_> {
    /// Relative gain at a depression whose sine is given.
    pub fn gain(&self, sin_depression: f64) -> f64 {
        let idx = ((sin_depression.clamp(-1.0, 1.0) + 1.0) * 0.5 * (GAIN_TABLE_SIZE - 1) as f64
            + 0.5) as usize;
        self.table[idx.min(GAIN_TABLE_SIZE - 1)] as f64
    }
}

/// The intensity model in use, with its state.
#[derive(Debug, Clone)]
enum Model {
    Ideal(Box<IdealModel>),
    Calibrated(Box<CalibratedModel>),
}

/// One sidescan (both sides), with its own seeded noise.
#[derive(Debug, Clone)]
pub struct Sidescan {
    samples: usize,
    range_m: f64,
    resolution_m: f64,
    params: SonarParams,
    /// Beam gain over sin(depression) in [-1, 1].
    gain_table: Vec<f32>,
    model: Model,
    /// The platform's (sway to starboard, heave down) of the ping pair in force, m.
    platform_m: (f64, f64),
    /// Scratch for the farm index's answers.
    keys: Vec<u64>,
    /// The last ping's echoes, port then starboard.
    echoes: [Vec<Echo>; 2],
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Port => 0,
        Side::Starboard => 1,
    }
}

impl Sidescan {
    /// A sidescan with the scenario's samples, range and model; `seed` drives its noise.
    pub fn new(spec: &SonarSpec, params: SonarParams, seed: u64) -> Self {
        Sidescan::with_calibration(spec, params, CalibratedParams::default(), seed)
    }

    /// As [`Sidescan::new`], with the calibrated model's constants given (used when the
    /// scenario's model is `calibrated`).
    pub fn with_calibration(
        spec: &SonarSpec,
        params: SonarParams,
        calibration: CalibratedParams,
        seed: u64,
    ) -> Self {
        let samples = spec.samples.max(1);
        let resolution_m = spec.range_m / samples as f64;
        let gain_table = (0..GAIN_TABLE_SIZE)
            .map(|i| {
                let s = -1.0 + 2.0 * i as f64 / (GAIN_TABLE_SIZE - 1) as f64;
                beam_gain(&params, s.asin()) as f32
            })
            .collect();
        let model = match spec.model {
            SonarModel::Ideal => Model::Ideal(Box::new(IdealModel::new(
                params.clone(),
                samples,
                resolution_m,
                seed,
            ))),
            SonarModel::Calibrated => Model::Calibrated(Box::new(CalibratedModel::new(
                calibration,
                samples,
                resolution_m,
                seed,
            ))),
        };
        Sidescan {
            samples,
            range_m: spec.range_m,
            resolution_m,
            params,
            gain_table,
            model,
            platform_m: (0.0, 0.0),
            keys: Vec::new(),
            echoes: [Vec::new(), Vec::new()],
        }
    }

    /// Slant range per sample, m.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The beam's (and the ideal model's) constants.
    pub fn params(&self) -> &SonarParams {
        &self.params
    }

    /// Which intensity model this sonar runs.
    pub fn model(&self) -> SonarModel {
        match self.model {
            Model::Ideal(_) => SonarModel::Ideal,
            Model::Calibrated(_) => SonarModel::Calibrated,
        }
    }

    /// What returned sound in the last ping of a side (ground truth, for calibration and
    /// pictures only).
    pub fn last_echoes(&self, side: Side) -> &[Echo] {
        &self.echoes[side_index(side)]
    }

    /// Synthesize one ping of one side. With the calibrated model a port ping starts a new ping
    /// pair (gain, sway and heave), which the starboard ping after it shares.
    pub fn ping(&mut self, g: &PingGeometry<'_>, side: Side) -> SonarPing {
        let sign = match side {
            Side::Port => -1.0,
            Side::Starboard => 1.0,
        };
        let (sh, ch) = g.heading_rad.sin_cos();
        let mut geometry = *g;
        if let Model::Calibrated(model) = &mut self.model {
            if side == Side::Port {
                self.platform_m = model.start_pair();
            }
            let (sway, heave) = self.platform_m;
            geometry.north_m -= sh * sway;
            geometry.east_m += ch * sway;
            geometry.depth_m += heave;
        }
        let g = &geometry;
        // Horizontal unit vectors: along track, and across track toward this side.
        let along = (ch, sh);
        let across = (-sh * sign, ch * sign);
        let hw = echoes::Hardware {
            along_track_half_angle_rad: self.params.along_track_half_angle_rad,
            anchor_size_m: self.params.anchor_size_m,
            kelp_shadow: self.params.kelp_shadow,
            kelp: match self.model {
                Model::Ideal(_) => self.params.kelp_strength > 0.0,
                Model::Calibrated(ref m) => m.params().kelp_excess > 0.0,
            },
        };
        let k = side_index(side);
        echoes::collect(
            g,
            along,
            across,
            self.range_m,
            &hw,
            &mut self.keys,
            &mut self.echoes[k],
        );
        let altitude = (g.seabed_depth_m - g.depth_m).max(0.01);
        let slope = g.seabed_gradient.0 * across.0 + g.seabed_gradient.1 * across.1;
        let root = (1.0 + slope * slope).sqrt();
        let foot_m = altitude / root;
        // First bottom return on this side: the foot of the perpendicular if it lies on this side.
        let bed = SeabedGeometry {
            altitude_m: altitude,
            slope,
            foot_m,
            first_return_m: if slope <= 0.0 { foot_m } else { altitude },
        };
        let beam = BeamPattern {
            table: &self.gain_table,
        };
        let samples = match &mut self.model {
            Model::Ideal(model) => model.render(&self.echoes[k], &bed, g.rpm, &beam),
            Model::Calibrated(model) => {
                let mut out = vec![0.0f32; self.samples];
                model.render(side, &self.echoes[k], bed.first_return_m, &beam, &mut out);
                out
            }
        };
        SonarPing {
            side,
            range_m: self.range_m,
            samples,
        }
    }
}

/// The vertical beam pattern at a depression angle (positive below the horizontal), relative.
pub fn beam_gain(p: &SonarParams, depression_rad: f64) -> f64 {
    let x = (depression_rad - p.beam_tilt_rad) / p.beam_half_width_rad;
    p.beam_floor + (1.0 - p.beam_floor) * (-x * x).exp()
}
