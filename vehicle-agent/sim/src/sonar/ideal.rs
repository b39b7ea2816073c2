//! The ideal intensity model (linear, 0-1, quantized to 8 bits like SAM's DeepVision), the
//! simulator's first sonar and the default: per sample i at slant range r = (i + 0.5) x resolution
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
//! Its ropes return four or more times the background: an easy sonar, not SAM's real one (that
//! is [`super::calibrated`]). Reads the ping's geometry only, never any autonomy state.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::echoes::Echo;
use super::{beam_gain, BeamPattern, SeabedGeometry, SonarParams, SAMPLE_LEVELS};
use hardware::RPM_LIMIT;

/// Size of the noise lookup tables (a power of two).
const TABLE_SIZE: usize = 4096;
const TABLE_MASK: u64 = (TABLE_SIZE - 1) as u64;
/// Entries of the seabed-scatter tables over sin(grazing) in [0, 1] (fine: the specular lobe
/// changes quickly near normal incidence).
const SCATTER_TABLE_SIZE: usize = 8192;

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

/// The ideal model's tables, noise and scratch.
#[derive(Debug, Clone)]
pub struct IdealModel {
    samples: usize,
    resolution_m: f64,
    params: SonarParams,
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

impl IdealModel {
    /// The model for `samples` samples of `resolution_m`; `seed` drives its noise.
    pub fn new(params: SonarParams, samples: usize, resolution_m: f64, seed: u64) -> Self {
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
        IdealModel {
            samples,
            resolution_m,
            params,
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

    /// The ideal targets of the echoes, in their order.
    fn targets_of(&mut self, echoes: &[Echo], beam: &BeamPattern<'_>) {
        self.targets.clear();
        let p = &self.params;
        for echo in echoes {
            match *echo {
                Echo::Rope {
                    range_m,
                    sin_depression,
                    ref curtain,
                    ..
                } => {
                    self.targets.push(Target::Point {
                        range_m,
                        level: p.rope_strength * beam.gain(sin_depression),
                        sigma_m: p.rope_return_sigma_m.max(self.resolution_m),
                    });
                    if let Some(c) = curtain {
                        self.targets.push(Target::Span {
                            from_m: c.near_m,
                            to_m: c.far_m,
                            level: p.kelp_strength * c.kelp * beam.gain(c.sin_depression_mid),
                        });
                        if let Some((from_m, to_m)) = c.shadow_m {
                            self.targets.push(Target::Shadow {
                                from_m,
                                to_m,
                                keep: 1.0 - p.kelp_shadow * c.kelp,
                            });
                        }
                    }
                }
                Echo::Buoy {
                    from_m,
                    to_m,
                    sin_depression,
                    ..
                } => self.targets.push(Target::Span {
                    from_m,
                    to_m,
                    level: p.buoy_strength * beam.gain(sin_depression),
                }),
                Echo::Anchor {
                    range_m,
                    half_m,
                    sin_depression,
                    shadow_to_m,
                    ..
                } => {
                    self.targets.push(Target::Span {
                        from_m: range_m - half_m,
                        to_m: range_m + half_m,
                        level: p.anchor_strength * beam.gain(sin_depression),
                    });
                    self.targets.push(Target::Shadow {
                        from_m: range_m + half_m,
                        to_m: shadow_to_m,
                        keep: 0.1,
                    });
                }
            }
        }
    }

    /// Synthesize one side's ping (values 0-1) from its echoes and seabed.
    pub fn render(
        &mut self,
        echoes: &[Echo],
        bed: &SeabedGeometry,
        rpm: f64,
        beam: &BeamPattern<'_>,
    ) -> Vec<f32> {
        self.targets_of(echoes, beam);
        let p = &self.params;
        let (altitude, slope, foot_m) = (bed.altitude_m, bed.slope, bed.foot_m);
        let rpm_frac = (rpm / RPM_LIMIT).clamp(-1.0, 1.0);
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
        let first = ((bed.first_return_m / res - 0.5).ceil().max(0.0) as usize).min(n);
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
                    beam.gain(sin_depression) as f32 * sin_grazing as f32
                        + lookup(&self.specular_table, sin_grazing)
                };
                let speckle = self.speckle_table[(bits & TABLE_MASK) as usize];
                x += scatter * self.seabed_level[i] * self.shade[i] * speckle;
            }
            let (c2, s2) = (cs * rot_c - sn * rot_s, sn * rot_c + cs * rot_s);
            cs = c2;
            sn = s2;
            *v = ((x.clamp(0.0, 1.0) * SAMPLE_LEVELS + 0.5) as u8) as f32 * (1.0 / SAMPLE_LEVELS);
        }
        out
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
}
