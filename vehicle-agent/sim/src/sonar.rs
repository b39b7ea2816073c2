//! Sidescan pings synthesized from geometry, one side at a time.
//!
//! Intensity model (linear, 0-1, quantized to 8 bits like SAM's DeepVision), per sample i at slant
//! range r = (i + 0.5) x resolution:
//! - water column: a dark level plus Gaussian noise; motor interference adds noise growing with
//!   rpm^2 and a faint periodic pattern;
//! - seabed from the first bottom return (the nadir, at the altitude) on: reflectivity x [vertical
//!   beam pattern(depression angle) x sin(grazing angle) + a specular lobe near normal incidence
//!   that makes the first return bright] x exp(-r / attenuation length), times Rayleigh speckle;
//!   objects cast acoustic shadows on it;
//! - ropes where they cross the beam plane: a return a few samples wide at their slant range;
//! - kelp hanging below a rope: patchy backscatter over the slant ranges of the curtain, which
//!   also half-shadows the seabed behind it;
//! - buoys: a wide return spanning the buoy's diameter (about 19 samples at 4 cm) at its range;
//! - anchors on the seabed: a bright return and a shadow.
//!
//! It reads the true farm (it is part of the simulated world) and never any autonomy state.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::farm::Farm;
use super::scenario::SonarSpec;
use hardware::{Side, SonarPing, RPM_LIMIT};

/// Size of the noise lookup tables (a power of two).
const TABLE_SIZE: usize = 4096;
const TABLE_MASK: u64 = (TABLE_SIZE - 1) as u64;
/// Entries of the beam-pattern table over sin(depression) in [-1, 1].
const GAIN_TABLE_SIZE: usize = 1024;
/// Entries of the seabed-scatter tables over sin(grazing) in [0, 1] (fine: the specular lobe
/// changes quickly near normal incidence).
const SCATTER_TABLE_SIZE: usize = 8192;
/// 8-bit samples (SAM's DeepVision gives 1000 8-bit samples per side).
const QUANTIZATION_LEVELS: f32 = 255.0;

/// Tunable constants of the intensity model.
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

/// Something in the water column or on the seabed that returns sound in this ping.
#[derive(Debug, Clone, Copy)]
enum Target {
    /// Return with a Gaussian profile at a range.
    Point {
        range_m: f64,
        level: f64,
        sigma_m: f64,
    },
    /// Return spread evenly over a range interval.
    Span { from_m: f64, to_m: f64, level: f64 },
    /// The seabed between these ranges is attenuated by `keep`.
    Shadow { from_m: f64, to_m: f64, keep: f64 },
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
    /// Seabed reflectivity x exp(-r / attenuation length) per sample.
    seabed_level: Vec<f32>,
    /// Seabed scatter over sin(grazing) when flat: beam gain x sin(grazing) + specular lobe.
    flat_scatter_table: Vec<f32>,
    /// The specular lobe alone over sin(grazing).
    specular_table: Vec<f32>,
    /// Rayleigh-amplitude speckle with mean 1, with the multiplicative noise folded in.
    speckle_table: Vec<f32>,
    /// Standard normal draws.
    normal_table: Vec<f32>,
    rng: ChaCha8Rng,
    targets: Vec<Target>,
    /// 1 / slant range per sample.
    inv_range: Vec<f64>,
    /// Per-ping scratch: target returns added, shadow factors.
    extra: Vec<f32>,
    shade: Vec<f32>,
}

impl Sidescan {
    /// A sidescan with the scenario's samples and range; `seed` drives its noise.
    pub fn new(spec: &SonarSpec, params: SonarParams, seed: u64) -> Self {
        let samples = spec.samples.max(1);
        let resolution_m = spec.range_m / samples as f64;
        let mut table_rng = ChaCha8Rng::seed_from_u64(0x50_4E_A4);
        let speckle_table = (0..TABLE_SIZE)
            .map(|_| {
                let u: f64 = table_rng.random_range(1e-12..1.0);
                // Rayleigh amplitude with unit mean: sqrt(-ln u) / (sqrt(pi) / 2).
                let rayleigh = (-u.ln()).sqrt() / (std::f64::consts::PI.sqrt() / 2.0);
                let mult: f64 = table_rng.sample(StandardNormal);
                (rayleigh * (1.0 + params.multiplicative_noise * mult)) as f32
            })
            .collect();
        let normal_table = (0..TABLE_SIZE)
            .map(|_| table_rng.sample::<f64, _>(StandardNormal) as f32)
            .collect();
        let gain_table = (0..GAIN_TABLE_SIZE)
            .map(|i| {
                let s = -1.0 + 2.0 * i as f64 / (GAIN_TABLE_SIZE - 1) as f64;
                beam_gain(&params, s.asin()) as f32
            })
            .collect();
        let seabed_level = (0..samples)
            .map(|i| {
                let r = (i as f64 + 0.5) * resolution_m;
                (params.seabed_reflectivity * (-r / params.attenuation_length_m).exp()) as f32
            })
            .collect();
        let specular = |sin_grazing: f64| {
            let incidence = sin_grazing.clamp(0.0, 1.0).acos() / params.specular_width_rad;
            params.specular_strength * (-incidence * incidence).exp()
        };
        let grid = |i: usize| i as f64 / (SCATTER_TABLE_SIZE - 1) as f64;
        let flat_scatter_table = (0..SCATTER_TABLE_SIZE)
            .map(|i| (beam_gain(&params, grid(i).asin()) * grid(i) + specular(grid(i))) as f32)
            .collect();
        let specular_table = (0..SCATTER_TABLE_SIZE)
            .map(|i| specular(grid(i)) as f32)
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0x50_4E);
        Sidescan {
            samples,
            range_m: spec.range_m,
            resolution_m,
            params,
            gain_table,
            seabed_level,
            flat_scatter_table,
            specular_table,
            speckle_table,
            normal_table,
            rng,
            targets: Vec::new(),
            inv_range: (0..samples)
                .map(|i| 1.0 / ((i as f64 + 0.5) * resolution_m))
                .collect(),
            extra: vec![0.0; samples],
            shade: vec![1.0; samples],
        }
    }

    /// Slant range per sample, m.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The intensity model's constants.
    pub fn params(&self) -> &SonarParams {
        &self.params
    }

    fn gain(&self, sin_depression: f64) -> f64 {
        let idx = ((sin_depression.clamp(-1.0, 1.0) + 1.0) * 0.5 * (GAIN_TABLE_SIZE - 1) as f64
            + 0.5) as usize;
        self.gain_table[idx.min(GAIN_TABLE_SIZE - 1)] as f64
    }

    /// Synthesize one ping of one side.
    pub fn ping(&mut self, g: &PingGeometry<'_>, side: Side) -> SonarPing {
        let sign = match side {
            Side::Port => -1.0,
            Side::Starboard => 1.0,
        };
        let (sh, ch) = g.heading_rad.sin_cos();
        // Horizontal unit vectors: along track, and across track toward this side.
        let along = (ch, sh);
        let across = (-sh * sign, ch * sign);
        self.collect_targets(g, along, across);

        let p = &self.params;
        let altitude = (g.seabed_depth_m - g.depth_m).max(0.01);
        let slope = g.seabed_gradient.0 * across.0 + g.seabed_gradient.1 * across.1;
        let root = (1.0 + slope * slope).sqrt();
        let foot_m = altitude / root;
        // First bottom return on this side: the foot of the perpendicular if it lies on this side.
        let first_return_m = if slope <= 0.0 { foot_m } else { altitude };
        let rpm_frac = (g.rpm / RPM_LIMIT).clamp(-1.0, 1.0);
        let motor = p.motor_noise_at_limit * rpm_frac * rpm_frac;
        let noise_std = (p.noise_std * p.noise_std + motor * motor).sqrt() as f32;
        let motor_pattern = (0.3 * motor) as f32;
        let omega = std::f64::consts::TAU / p.motor_pattern_period_samples;
        let phase0: f64 = self.rng.random_range(0.0..std::f64::consts::TAU);
        let (mut cs, mut sn) = (phase0.cos() as f32, phase0.sin() as f32);
        let (rot_c, rot_s) = (omega.cos() as f32, omega.sin() as f32);
        let res = self.resolution_m;
        let n = self.samples;
        let water = p.water_level as f32;

        // Targets (added, each with its own speckle) and shadows (multiplied) into per-sample
        // buffers first, so the main loop makes one pass.
        self.extra.iter_mut().for_each(|v| *v = 0.0);
        self.shade.iter_mut().for_each(|v| *v = 1.0);
        for k in 0..self.targets.len() {
            match self.targets[k] {
                Target::Point {
                    range_m,
                    level,
                    sigma_m,
                } => {
                    let (a, b) = self
                        .index_span(range_m - 3.0 * sigma_m - res, range_m + 3.0 * sigma_m + res);
                    let fluct = self.speckle(0.25);
                    for i in a..b {
                        let z = ((i as f64 + 0.5) * res - range_m) / sigma_m;
                        self.extra[i] += (level * fluct * (-0.5 * z * z).exp()) as f32;
                    }
                }
                Target::Span {
                    from_m,
                    to_m,
                    level,
                } => {
                    let (a, b) = self.index_span(from_m, to_m);
                    for i in a..b {
                        let bits = self.rng.next_u64();
                        self.extra[i] +=
                            level as f32 * self.speckle_table[(bits & TABLE_MASK) as usize];
                    }
                }
                Target::Shadow { from_m, to_m, keep } => {
                    let (a, b) = self.index_span(from_m, to_m);
                    for v in &mut self.shade[a..b] {
                        *v *= keep as f32;
                    }
                }
            }
        }

        // One pass: water column, seabed with speckle, noise, motor interference, quantization.
        let first = ((first_return_m / res - 0.5).ceil().max(0.0) as usize).min(n);
        let flat = slope == 0.0;
        let scale = (SCATTER_TABLE_SIZE - 1) as f64;
        let lookup = |table: &[f32], s: f64| {
            table[((s.clamp(0.0, 1.0) * scale + 0.5) as usize).min(SCATTER_TABLE_SIZE - 1)]
        };
        let mut out = vec![0.0f32; n];
        let mut bits = 0u64;
        for (i, v) in out.iter_mut().enumerate() {
            // Each sample uses 24 random bits: two samples per 64-bit draw.
            bits = if i & 1 == 0 {
                self.rng.next_u64()
            } else {
                bits >> 24
            };
            let normal = self.normal_table[((bits >> 12) & TABLE_MASK) as usize];
            let mut x = water + noise_std * normal + motor_pattern * (1.0 + cs) + self.extra[i];
            if i >= first {
                let inv_r = self.inv_range[i];
                let sin_grazing = foot_m * inv_r;
                let scatter = if flat {
                    // Over a flat seabed the depression and grazing angles are equal.
                    lookup(&self.flat_scatter_table, sin_grazing)
                } else {
                    let r = 1.0 / inv_r;
                    let y = (-altitude * slope
                        + ((1.0 + slope * slope) * r * r - altitude * altitude)
                            .max(0.0)
                            .sqrt())
                        / (1.0 + slope * slope);
                    let sin_depression = (altitude + slope * y) * inv_r;
                    self.gain(sin_depression) as f32 * sin_grazing as f32
                        + lookup(&self.specular_table, sin_grazing)
                };
                let speckle = self.speckle_table[(bits & TABLE_MASK) as usize];
                x += scatter * self.seabed_level[i] * self.shade[i] * speckle;
            }
            let (c2, s2) = (cs * rot_c - sn * rot_s, sn * rot_c + cs * rot_s);
            cs = c2;
            sn = s2;
            *v = ((x.clamp(0.0, 1.0) * QUANTIZATION_LEVELS + 0.5) as u8) as f32
                * (1.0 / QUANTIZATION_LEVELS);
        }
        SonarPing {
            side,
            range_m: self.range_m,
            samples: out,
        }
    }

    /// A mild fluctuation factor with mean 1 and the given relative spread.
    fn speckle(&mut self, spread: f64) -> f64 {
        let bits = self.rng.next_u64();
        let n = self.normal_table[(bits & TABLE_MASK) as usize] as f64;
        (1.0 + spread * n).max(0.2)
    }

    /// Sample indices covering slant ranges [from, to).
    fn index_span(&self, from_m: f64, to_m: f64) -> (usize, usize) {
        let a = (from_m / self.resolution_m)
            .floor()
            .clamp(0.0, self.samples as f64) as usize;
        let b = (to_m / self.resolution_m)
            .ceil()
            .clamp(0.0, self.samples as f64) as usize;
        (a, b.max(a))
    }

    /// Ropes, kelp, buoys and anchors seen by this side in this ping.
    fn collect_targets(&mut self, g: &PingGeometry<'_>, along: (f64, f64), across: (f64, f64)) {
        self.targets.clear();
        let p = self.params.clone();
        let range = self.range_m;
        let z = g.depth_m;
        let rel = |n: f64, e: f64| {
            let (dn, de) = (n - g.north_m, e - g.east_m);
            (dn * along.0 + de * along.1, dn * across.0 + de * across.1)
        };
        for rope in &g.farm.ropes {
            let b = rope.bbox;
            if g.north_m < b[0] - range
                || g.north_m > b[2] + range
                || g.east_m < b[1] - range
                || g.east_m > b[3] + range
            {
                continue;
            }
            for w in rope.points.windows(2) {
                let (a0, y0) = rel(w[0].north_m, w[0].east_m);
                let (a1, y1) = rel(w[1].north_m, w[1].east_m);
                if (a0 > 0.0 && a1 > 0.0) || (a0 < 0.0 && a1 < 0.0) || a0 == a1 {
                    continue;
                }
                if let Some(s_break) = rope.break_along_m {
                    if w[0].along_m <= s_break && s_break <= w[1].along_m {
                        continue;
                    }
                }
                let t = a0 / (a0 - a1);
                let y = y0 + t * (y1 - y0);
                if y <= 0.0 {
                    continue;
                }
                let depth = w[0].depth_m + t * (w[1].depth_m - w[0].depth_m);
                let kelp = w[0].kelp as f64 + t * (w[1].kelp as f64 - w[0].kelp as f64);
                let dz = depth - z;
                let r = y.hypot(dz);
                if r >= range {
                    continue;
                }
                let level = p.rope_strength * self.gain(dz / r);
                self.targets.push(Target::Point {
                    range_m: r,
                    level,
                    sigma_m: p.rope_return_sigma_m.max(self.resolution_m),
                });
                if kelp > 0.0 && p.kelp_strength > 0.0 {
                    let top = depth + 0.1;
                    let bottom = (depth + g.farm.kelp_length_m).min(g.seabed_depth_m);
                    if bottom > top {
                        let near = if z >= top && z <= bottom {
                            y
                        } else {
                            y.hypot(top - z).min(y.hypot(bottom - z))
                        };
                        let far = y.hypot(top - z).max(y.hypot(bottom - z));
                        let mid_dz = 0.5 * (top + bottom) - z;
                        let level = p.kelp_strength * kelp * self.gain(mid_dz / y.hypot(mid_dz));
                        self.targets.push(Target::Span {
                            from_m: near,
                            to_m: far,
                            level,
                        });
                        // Rays to the seabed that pass through the curtain lose part of their energy.
                        let alt = g.seabed_depth_m - z;
                        if alt > 0.0 && bottom > z {
                            // Ground distances whose rays cross the curtain between top and bottom.
                            let y_far = if top > z {
                                y * alt / (top - z)
                            } else {
                                f64::INFINITY
                            };
                            let y_near = y * alt / (bottom - z).max(1e-6);
                            let (from_y, to_y) = (y_near.max(y), y_far);
                            if to_y > from_y {
                                let from_r = from_y.hypot(alt);
                                let to_r = if to_y.is_finite() {
                                    to_y.hypot(alt)
                                } else {
                                    range
                                };
                                self.targets.push(Target::Shadow {
                                    from_m: from_r,
                                    to_m: to_r,
                                    keep: 1.0 - p.kelp_shadow * kelp,
                                });
                            }
                        }
                    }
                }
            }
        }
        let radius = g.farm.buoy_radius_m;
        for buoy in g.farm.buoys.iter().filter(|b| b.present) {
            let (a, y) = rel(buoy.north_m, buoy.east_m);
            if y <= 0.0 || y > range {
                continue;
            }
            let half_footprint = radius + y * p.along_track_half_angle_rad;
            if a.abs() >= half_footprint {
                continue;
            }
            let chord = (radius * radius - (a.abs().min(radius)).powi(2))
                .sqrt()
                .max(0.3 * radius);
            let r = y.hypot(z) - chord;
            if r <= 0.0 || r >= range {
                continue;
            }
            let level = p.buoy_strength * self.gain(-z / y.hypot(z));
            self.targets.push(Target::Span {
                from_m: r,
                to_m: r + 2.0 * chord,
                level,
            });
        }
        for anchor in &g.farm.anchors {
            let (a, y) = rel(anchor.north_m, anchor.east_m);
            let half = 0.5 * p.anchor_size_m;
            if y <= 0.0 || a.abs() > half + y * p.along_track_half_angle_rad {
                continue;
            }
            let alt = anchor.depth_m - z;
            let r = y.hypot(alt);
            if r >= range || alt <= p.anchor_size_m {
                continue;
            }
            let level = p.anchor_strength * self.gain(alt / r);
            self.targets.push(Target::Span {
                from_m: r - half,
                to_m: r + half,
                level,
            });
            // Shadow: the block hides the seabed out to where its top's ray meets the ground.
            let ground_end = (y + half) * alt / (alt - p.anchor_size_m);
            self.targets.push(Target::Shadow {
                from_m: r + half,
                to_m: ground_end.hypot(alt),
                keep: 0.1,
            });
        }
    }
}

/// The vertical beam pattern at a depression angle (positive below the horizontal), relative.
pub fn beam_gain(p: &SonarParams, depression_rad: f64) -> f64 {
    let x = (depression_rad - p.beam_tilt_rad) / p.beam_half_width_rad;
    p.beam_floor + (1.0 - p.beam_floor) * (-x * x).exp()
}
