//! The calibrated intensity model: pings that look like SAM's real ones over the algae farm
//! (`testdata/sidescan/sam-algae-farm`, figures in its `measured-statistics.json`): grey levels
//! with narrow, range-correlated speckle; the transmit ring-down; a seabed first return that rises
//! within a few samples and fades beyond, with texture and bright and dark streaks; faint ropes,
//! buoys about twice their surroundings; gain wander with bright and weak runs, rare missing
//! pings, clutter in the water; the platform's small sway and heave.
//!
//! Part of the simulated world: reads the ping's geometry only, never any autonomy state.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Gamma, StandardNormal};

use super::echoes::Echo;
use super::{BeamPattern, SAMPLE_LEVELS};
use hardware::Side;

/// The recording's sample spacing, m: SAM's DeepVision, 1000 samples a side, taken as 40 m range
/// (the range is not recorded; 40 m puts its ropes and seabed where SAM's 1 m line depth and 3 m
/// standoff over 10-16 m of water put them). Profiles measured in samples are converted with it.
pub const RECORDING_SAMPLE_M: f64 = 0.04;

/// Size of the speckle table (a power of two).
const NOISE_TABLE_SIZE: usize = 4096;
const NOISE_BITS: u32 = 12;
const NOISE_MASK: u64 = (NOISE_TABLE_SIZE - 1) as u64;
/// Independent draws box-averaged into one speckle value: the recording's range correlation
/// (0.77 at lag 1, 0.51 at lag 2, 0.09 at lag 5) is that of a 4-sample moving average
/// (0.75, 0.50, 0) plus the slow profile.
const SPECKLE_BOX: usize = 4;

/// The ring-down: mean level over the water column's, at samples 0, 2, ..., 58 from nadir
/// (measured-statistics.json `ring_down.mean_samples_0_59_every_2` over its water level 43.9),
/// then the mean profile at 100 and 150 samples (46.9, 44.3), level from 200 on.
const RING_DOWN_RATIO: [(f64, f64); 33] = [
    (0.0, 4.56),
    (2.0, 2.72),
    (4.0, 2.34),
    (6.0, 2.13),
    (8.0, 1.99),
    (10.0, 1.90),
    (12.0, 1.82),
    (14.0, 1.74),
    (16.0, 1.69),
    (18.0, 1.64),
    (20.0, 1.58),
    (22.0, 1.55),
    (24.0, 1.50),
    (26.0, 1.47),
    (28.0, 1.44),
    (30.0, 1.41),
    (32.0, 1.38),
    (34.0, 1.36),
    (36.0, 1.34),
    (38.0, 1.32),
    (40.0, 1.31),
    (42.0, 1.29),
    (44.0, 1.28),
    (46.0, 1.28),
    (48.0, 1.28),
    (50.0, 1.26),
    (52.0, 1.24),
    (54.0, 1.21),
    (56.0, 1.20),
    (58.0, 1.21),
    (100.0, 1.07),
    (150.0, 1.01),
    (200.0, 1.0),
];

/// Constants of the calibrated model, each with the figure of the recording it reproduces. Levels,
/// ratios and profiles are read off the figures; spreads and correlations that several figures
/// depend on together (texture, brightness, sway, rise) were fitted by hand until every check of
/// `sim::calibration` passes on seeds 1-3 (`vehicle-agent sim calibration` prints them).
#[derive(Debug, Clone, PartialEq)]
pub struct CalibratedParams {
    /// Grey level of the water column beyond the ring-down (far samples 600-999 of the recording
    /// average 43.1-44.4).
    pub water_level_grey: f64,
    /// Speckle standard deviation in grey levels at the water level, and its growth per grey
    /// level of mean: block-normalised std/mean 0.18 in the water column (mean 44) and 0.16 on
    /// the seabed (mean 63), i.e. about 7.9 and 10.1 grey levels.
    pub speckle_std_grey: f64,
    pub speckle_std_per_grey: f64,
    /// Gamma shape of one speckle draw before the 4-sample average (the average's shape is four
    /// times it: the recording's block-normalised gamma shape is 30-44).
    pub speckle_draw_shape: f64,
    /// Correlation of the speckle from one ping to the next (the recording's water column: 0.14
    /// along track, part of it the ring-down's common profile).
    pub speckle_ping_correlation: f64,
    /// Correlation of the seabed's speckle from one ping to the next: the same scatterers stay in
    /// the along-track footprint over several pings (the recording's seabed: 0.80-0.82 along
    /// track with 0.81 at range lag 1 and 0.48-0.57 at lag 5, i.e. mostly speckle that persists
    /// along track, not texture).
    pub seabed_speckle_ping_correlation: f64,
    /// The seabed's excess over the water level just after the first return, and how fast it
    /// decays with the slant range beyond it (the aligned mean profile: 1.75x at +5 samples,
    /// 1.43x at +55, 1.23x at +100, 1.14x at +150).
    pub seabed_edge_excess: f64,
    pub seabed_edge_decay_m: f64,
    pub seabed_plateau_excess: f64,
    pub seabed_plateau_decay_m: f64,
    /// Slant range where the seabed fades into the water column, and the width of the fade (the
    /// excess is gone by 420-500 samples whatever the altitude).
    pub seabed_fade_range_m: f64,
    pub seabed_fade_width_m: f64,
    /// The first return's rise, median and log-normal spread per ping (10-90 % rise of 9-ping
    /// groups: median 12 samples, p10 1, p90 24).
    pub seabed_rise_m: f64,
    pub seabed_rise_spread: f64,
    /// Per-ping brightness of the seabed, log-normal, and its correlation from ping to ping
    /// (per-ping contrast median 1.64, p10 1.28, p90 2.08; the seabed's horizontal streaks).
    pub seabed_brightness_spread: f64,
    pub seabed_brightness_ping_correlation: f64,
    /// Seabed texture: relative spread, correlation from one sample to the next and from one
    /// ping to the next (seabed correlation 0.81 / 0.65 / 0.48 at range lags 1, 2, 5; 0.80 along
    /// track).
    pub seabed_texture_spread: f64,
    pub seabed_texture_range_correlation: f64,
    pub seabed_texture_ping_correlation: f64,
    /// Wander of the first return's range, m, and its correlation from ping to ping (a wavy edge).
    pub seabed_edge_wander_m: f64,
    pub seabed_edge_wander_ping_correlation: f64,
    /// A rope's peak excess over the water level in the main lobe, its log-normal spread from
    /// ping to ping and its profile's standard deviation, m (peak over the median 6-30 samples
    /// away: median 1.77 port, 1.48 starboard, p10 1.29, p90 2.28; 3 samples wide at half height).
    pub rope_excess: f64,
    pub rope_spread: f64,
    pub rope_sigma_m: f64,
    /// Excess of dense kelp over the water level (assumed faint: the recording shows thin ropes,
    /// no bright curtain below them).
    pub kelp_excess: f64,
    /// A buoy's excess over the water level in the main lobe (5 x 5 peak over the median of its
    /// neighbourhood 1.98-2.40, raw maxima 139-164).
    pub buoy_excess: f64,
    /// An anchor block's excess (assumed like a buoy's: none is in the recording).
    pub anchor_excess: f64,
    /// Clutter (fish, bubbles, debris): streaks started per ping and side, their length in pings,
    /// excess and range limits, m (the recording's uncertain stretches list a few short streaks
    /// and objects at 35-300 samples in 4608 pings).
    pub clutter_rate_per_ping: f64,
    pub clutter_pings: (u32, u32),
    pub clutter_excess: (f64, f64),
    pub clutter_range_m: (f64, f64),
    /// Gain: the slow wander's log spread and correlation time in pings, the ping-to-ping log
    /// jitter (level of samples 45-999: ratio to its 101-ping running median p1 0.96, p99 1.06;
    /// ping-to-ping change median 0.8 %, log step std 0.015).
    pub gain_slow_spread: f64,
    pub gain_slow_pings: f64,
    pub gain_jitter: f64,
    /// Each side's own gain: log spread and correlation from ping to ping (port over starboard
    /// level p10 0.92, p90 1.07, yet a ping-to-ping change of only 0.8 %: a slow difference).
    pub side_gain_spread: f64,
    pub side_gain_ping_correlation: f64,
    /// Bright runs: started per ping, length in pings, factor (1.32x over 10 pings, 1.32x over 8,
    /// 1.34x over 17, and short 1.1-1.15x ones: six in 4608 pings).
    pub bright_run_rate_per_ping: f64,
    pub bright_run_pings: (u32, u32),
    pub bright_run_factor: (f64, f64),
    /// Weak runs (0.82-0.89x over 1-11 pings: five in 4608 pings).
    pub weak_run_rate_per_ping: f64,
    pub weak_run_pings: (u32, u32),
    pub weak_run_factor: (f64, f64),
    /// A side's ping missing (all zero). None in the recording's 4608; real sonars drop pings.
    pub missing_ping_rate: f64,
    /// The platform's sway and heave the vehicle model leaves out, m, and their correlation from
    /// ping to ping (the rope's range wanders 1.3-2.8 samples about its 101-ping moving mean,
    /// 0.2 samples a ping).
    pub sway_m: f64,
    pub heave_m: f64,
    pub platform_ping_correlation: f64,
}

impl Default for CalibratedParams {
    fn default() -> Self {
        CalibratedParams {
            water_level_grey: 43.0,
            speckle_std_grey: 7.9,
            speckle_std_per_grey: 0.116,
            speckle_draw_shape: 7.0,
            speckle_ping_correlation: 0.0,
            seabed_speckle_ping_correlation: 0.75,
            seabed_edge_excess: 0.40,
            seabed_edge_decay_m: 1.6,
            seabed_plateau_excess: 0.38,
            seabed_plateau_decay_m: 6.0,
            seabed_fade_range_m: 18.4,
            seabed_fade_width_m: 1.0,
            seabed_rise_m: 0.12,
            seabed_rise_spread: 0.8,
            seabed_brightness_spread: 0.2,
            seabed_brightness_ping_correlation: 0.97,
            seabed_texture_spread: 0.6,
            seabed_texture_range_correlation: 0.96,
            seabed_texture_ping_correlation: 0.97,
            seabed_edge_wander_m: 0.06,
            seabed_edge_wander_ping_correlation: 0.7,
            rope_excess: 0.7,
            rope_spread: 0.3,
            rope_sigma_m: 0.045,
            kelp_excess: 0.08,
            buoy_excess: 1.6,
            anchor_excess: 1.6,
            clutter_rate_per_ping: 0.002,
            clutter_pings: (5, 40),
            clutter_excess: (0.3, 0.8),
            clutter_range_m: (1.5, 12.0),
            gain_slow_spread: 0.03,
            gain_slow_pings: 300.0,
            gain_jitter: 0.006,
            side_gain_spread: 0.023,
            side_gain_ping_correlation: 0.97,
            bright_run_rate_per_ping: 0.0007,
            bright_run_pings: (1, 17),
            bright_run_factor: (1.1, 1.35),
            weak_run_rate_per_ping: 0.0006,
            weak_run_pings: (1, 11),
            weak_run_factor: (0.82, 0.9),
            missing_ping_rate: 0.0002,
            sway_m: 0.11,
            heave_m: 0.04,
            platform_ping_correlation: 0.98,
        }
    }
}

/// A first-order autoregressive process with a stationary spread.
#[derive(Debug, Clone, Copy)]
struct Ar1 {
    x: f64,
    rho: f64,
    innovation: f64,
}

impl Ar1 {
    fn new(spread: f64, rho: f64, rng: &mut ChaCha8Rng) -> Ar1 {
        let rho = rho.clamp(0.0, 0.999_999);
        let start: f64 = rng.sample(StandardNormal);
        Ar1 {
            x: spread * start,
            rho,
            innovation: spread * (1.0 - rho * rho).sqrt(),
        }
    }

    fn step(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        let n: f64 = rng.sample(StandardNormal);
        self.x = self.rho * self.x + self.innovation * n;
        self.x
    }
}

/// A transient scatterer in the water column, seen for a few pings.
#[derive(Debug, Clone, Copy)]
struct Clutter {
    range_m: f64,
    drift_m: f64,
    excess: f64,
    pings_left: u32,
}

/// The state one side keeps from ping to ping.
#[derive(Debug, Clone)]
struct SideState {
    gain: Ar1,
    edge: Ar1,
    brightness: Ar1,
    /// Seabed texture by sample beyond the first return.
    texture: Vec<f32>,
    /// The last ping's speckle (for its ping-to-ping correlation).
    last_noise: Vec<f32>,
    clutter: Vec<Clutter>,
}

/// A run of brighter or weaker pings in force.
#[derive(Debug, Clone, Copy)]
struct Run {
    factor: f64,
    pings_left: u32,
}

/// The calibrated model of one sidescan (both sides).
#[derive(Debug, Clone)]
pub struct CalibratedModel {
    params: CalibratedParams,
    samples: usize,
    resolution_m: f64,
    rng: ChaCha8Rng,
    /// Standardised gamma draws (mean 0, variance 1).
    noise_table: Vec<f32>,
    /// Standard normal draws.
    normal_table: Vec<f32>,
    /// Water level x ring-down per sample, grey levels.
    water: Vec<f32>,
    /// The seabed's fade with slant range per sample.
    fade: Vec<f32>,
    /// The edge's and the plateau's decay d samples past the first return.
    edge_decay: Vec<f32>,
    plateau_decay: Vec<f32>,
    slow_gain: Ar1,
    sway: Ar1,
    heave: Ar1,
    run: Option<Run>,
    /// Gain of the ping pair in force.
    pair_gain: f64,
    sides: [SideState; 2],
    /// Per-ping scratch: target excess (water-level units) and seabed shade.
    extra: Vec<f32>,
    shade: Vec<f32>,
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Port => 0,
        Side::Starboard => 1,
    }
}

/// A grey level as the sonar stores it: 8 bits, returned as 0-1.
fn quantize(grey: f32) -> f32 {
    ((grey.clamp(0.0, SAMPLE_LEVELS) + 0.5) as u8) as f32 * (1.0 / SAMPLE_LEVELS)
}

/// Linear interpolation in a table of (x, y) with ascending x; the ends extend flat.
fn interpolate(table: &[(f64, f64)], x: f64) -> f64 {
    match table.iter().position(|(tx, _)| *tx >= x) {
        None => table.last().map_or(1.0, |t| t.1),
        Some(0) => table[0].1,
        Some(i) => {
            let ((x0, y0), (x1, y1)) = (table[i - 1], table[i]);
            y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        }
    }
}

impl CalibratedModel {
    /// A model for `samples` samples of `resolution_m`; `seed` drives its noise.
    pub fn new(params: CalibratedParams, samples: usize, resolution_m: f64, seed: u64) -> Self {
        let mut table_rng = ChaCha8Rng::seed_from_u64(0xCA_11_B8);
        let shape = params.speckle_draw_shape.max(0.1);
        let gamma =
            Gamma::new(shape, 1.0).unwrap_or_else(|_| Gamma::new(1.0, 1.0).expect("shape 1"));
        let noise_table = (0..NOISE_TABLE_SIZE)
            .map(|_| ((table_rng.sample(gamma) - shape) / shape.sqrt()) as f32)
            .collect();
        let normal_table = (0..NOISE_TABLE_SIZE)
            .map(|_| table_rng.sample::<f64, _>(StandardNormal) as f32)
            .collect();
        let water = (0..samples)
            .map(|i| {
                let recording_sample = (i as f64 + 0.5) * resolution_m / RECORDING_SAMPLE_M - 0.5;
                (params.water_level_grey * interpolate(&RING_DOWN_RATIO, recording_sample)) as f32
            })
            .collect();
        let fade = (0..samples)
            .map(|i| {
                let r = (i as f64 + 0.5) * resolution_m;
                (1.0 / (1.0
                    + ((r - params.seabed_fade_range_m) / params.seabed_fade_width_m.max(1e-6))
                        .exp())) as f32
            })
            .collect();
        let decay = |length_m: f64| -> Vec<f32> {
            (0..samples)
                .map(|d| (-(d as f64) * resolution_m / length_m.max(1e-6)).exp() as f32)
                .collect()
        };
        let (edge_decay, plateau_decay) = (
            decay(params.seabed_edge_decay_m),
            decay(params.seabed_plateau_decay_m),
        );
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0xCA_11);
        let slow_rho = (-1.0 / params.gain_slow_pings.max(1.0)).exp();
        let slow_gain = Ar1::new(params.gain_slow_spread, slow_rho, &mut rng);
        let sway = Ar1::new(params.sway_m, params.platform_ping_correlation, &mut rng);
        let heave = Ar1::new(params.heave_m, params.platform_ping_correlation, &mut rng);
        let mut side = || SideState {
            gain: Ar1::new(
                params.side_gain_spread,
                params.side_gain_ping_correlation,
                &mut rng,
            ),
            edge: Ar1::new(
                params.seabed_edge_wander_m,
                params.seabed_edge_wander_ping_correlation,
                &mut rng,
            ),
            brightness: Ar1::new(
                params.seabed_brightness_spread,
                params.seabed_brightness_ping_correlation,
                &mut rng,
            ),
            texture: vec![0.0; samples],
            last_noise: vec![0.0; samples],
            clutter: Vec::new(),
        };
        let sides = [side(), side()];
        let mut model = CalibratedModel {
            params,
            samples,
            resolution_m,
            rng,
            noise_table,
            normal_table,
            water,
            fade,
            edge_decay,
            plateau_decay,
            slow_gain,
            sway,
            heave,
            run: None,
            pair_gain: 1.0,
            sides,
            extra: vec![0.0; samples],
            shade: vec![1.0; samples],
        };
        // Start the texture in its stationary state.
        for k in 0..2 {
            model.refresh_texture(k, 0.0);
        }
        model
    }

    /// The model's constants.
    pub fn params(&self) -> &CalibratedParams {
        &self.params
    }

    /// Advance what a ping pair shares (gain, sway, heave); called before the port ping. Returns
    /// the platform's (sway to starboard, heave down), m, for this pair.
    pub fn start_pair(&mut self) -> (f64, f64) {
        let p = &self.params;
        let slow = self.slow_gain.step(&mut self.rng);
        let jitter: f64 = self.rng.sample::<f64, _>(StandardNormal) * p.gain_jitter;
        let run_factor = match self.run.as_mut() {
            Some(run) if run.pings_left > 0 => {
                run.pings_left -= 1;
                run.factor
            }
            _ => {
                self.run = None;
                let u: f64 = self.rng.random();
                let (rate_b, rate_w) = (p.bright_run_rate_per_ping, p.weak_run_rate_per_ping);
                let pick = |rng: &mut ChaCha8Rng, pings: (u32, u32), factor: (f64, f64)| Run {
                    pings_left: rng.random_range(pings.0.max(1)..=pings.1.max(pings.0.max(1))) - 1,
                    factor: rng.random_range(factor.0.min(factor.1)..=factor.1.max(factor.0)),
                };
                if u < rate_b {
                    self.run = Some(pick(&mut self.rng, p.bright_run_pings, p.bright_run_factor));
                } else if u < rate_b + rate_w {
                    self.run = Some(pick(&mut self.rng, p.weak_run_pings, p.weak_run_factor));
                }
                self.run.map_or(1.0, |r| r.factor)
            }
        };
        self.pair_gain = (slow + jitter).exp() * run_factor;
        (
            self.sway.step(&mut self.rng),
            self.heave.step(&mut self.rng),
        )
    }

    /// New texture for the next ping: correlated along range, keeping `rho` of the last ping's
    /// (0 draws it afresh).
    fn refresh_texture(&mut self, k: usize, rho: f64) {
        let p = &self.params;
        let a = p.seabed_texture_range_correlation.clamp(0.0, 0.9999) as f32;
        let fresh_a = (1.0 - a * a).sqrt();
        let rho = rho.clamp(0.0, 0.9999) as f32;
        let fresh = (1.0 - rho * rho).sqrt();
        let mut xi = 0.0f32;
        let mut bits = 0u64;
        let texture = &mut self.sides[k].texture;
        for (d, t) in texture.iter_mut().enumerate() {
            if d % 5 == 0 {
                bits = self.rng.next_u64();
            }
            let n = self.normal_table[(bits & NOISE_MASK) as usize];
            bits >>= NOISE_BITS;
            xi = if d == 0 { n } else { a * xi + fresh_a * n };
            *t = rho * *t + fresh * xi;
        }
    }

    /// Render one side's ping into `out` (values 0-1). `first_return_m` is where the seabed
    /// starts on this side, `beam` the vertical beam pattern.
    pub fn render(
        &mut self,
        side: Side,
        echoes: &[Echo],
        first_return_m: f64,
        beam: &BeamPattern<'_>,
        out: &mut [f32],
    ) {
        let k = side_index(side);
        let n = self.samples.min(out.len());
        let p = self.params.clone();
        let missing = self.rng.random::<f64>() < p.missing_ping_rate;
        let side_gain = self.sides[k].gain.step(&mut self.rng).exp();
        let gain = (self.pair_gain * side_gain) as f32;
        let res = self.resolution_m;
        // Seabed for this ping: brightness, edge wander, rise.
        let brightness = {
            let x = self.sides[k].brightness.step(&mut self.rng);
            (x - 0.5 * p.seabed_brightness_spread * p.seabed_brightness_spread).exp() as f32
        };
        let wander_m = self.sides[k].edge.step(&mut self.rng);
        let rise_draw: f64 = self.rng.sample(StandardNormal);
        let rise_samples =
            ((p.seabed_rise_m * (p.seabed_rise_spread * rise_draw).exp()) / res).max(0.5) as f32;
        self.refresh_texture(k, p.seabed_texture_ping_correlation);

        // Targets (excess in water-level units) and shadows into the per-sample buffers.
        self.extra[..n].iter_mut().for_each(|v| *v = 0.0);
        self.shade[..n].iter_mut().for_each(|v| *v = 1.0);
        for echo in echoes {
            match *echo {
                Echo::Rope {
                    range_m,
                    sin_depression,
                    ref curtain,
                    ..
                } => {
                    let fluct = (p.rope_spread * self.rng.sample::<f64, _>(StandardNormal)).exp();
                    let level = p.rope_excess * beam.gain(sin_depression) * fluct;
                    self.add_point(range_m, level, p.rope_sigma_m.max(0.5 * res));
                    if let Some(c) = curtain {
                        let level = p.kelp_excess * c.kelp * beam.gain(c.sin_depression_mid);
                        self.add_span(c.near_m, c.far_m, level);
                        if let Some((from_m, to_m)) = c.shadow_m {
                            self.multiply_shade(from_m, to_m, 1.0 - c.shadow_fraction * c.kelp);
                        }
                    }
                }
                Echo::Buoy {
                    from_m,
                    to_m,
                    sin_depression,
                    ..
                } => {
                    self.add_span(from_m, to_m, p.buoy_excess * beam.gain(sin_depression));
                }
                Echo::Anchor {
                    range_m,
                    half_m,
                    sin_depression,
                    shadow_to_m,
                    ..
                } => {
                    self.add_span(
                        range_m - half_m,
                        range_m + half_m,
                        p.anchor_excess * beam.gain(sin_depression),
                    );
                    self.multiply_shade(range_m + half_m, shadow_to_m, 0.1);
                }
            }
        }
        self.update_clutter(k, n as f64 * res);
        for c in self.sides[k].clutter.clone() {
            self.add_point(c.range_m, c.excess, 1.5 * res.max(RECORDING_SAMPLE_M));
        }

        if missing {
            out[..n].iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        // Two passes: the speckle (serial: random draws, the 4-sample box, the ping-to-ping
        // memory), then the levels and quantization (no draws, plain slices).
        let first = (first_return_m + wander_m) / res - 0.5;
        let start = (first.ceil().max(0.0) as usize).min(n);
        let offset = (start as f64 - first).max(0.0) * res;
        let edge0 =
            (p.seabed_edge_excess * (-offset / p.seabed_edge_decay_m.max(1e-6)).exp()) as f32;
        let plateau0 =
            (p.seabed_plateau_excess * (-offset / p.seabed_plateau_decay_m.max(1e-6)).exp()) as f32;
        let texture_spread = p.seabed_texture_spread as f32;
        let (std0, std_slope) = (
            (p.speckle_std_grey - p.speckle_std_per_grey * p.water_level_grey) as f32,
            p.speckle_std_per_grey as f32,
        );
        let rho_water = p.speckle_ping_correlation.clamp(0.0, 0.9999) as f32;
        let rho_bed = p.seabed_speckle_ping_correlation.clamp(0.0, 0.9999) as f32;
        let (fresh_water, fresh_bed) = (
            (1.0 - rho_water * rho_water).sqrt(),
            (1.0 - rho_bed * rho_bed).sqrt(),
        );
        let side_state = &mut self.sides[k];
        {
            let noise = &mut side_state.last_noise[..n];
            let mut ring = [0.0f32; SPECKLE_BOX];
            let mut box_sum = 0.0f32;
            let mut bits = 0u64;
            let draws_per_u64 = (64 / NOISE_BITS) as usize;
            for i in 0..n + SPECKLE_BOX - 1 {
                if i % draws_per_u64 == 0 {
                    bits = self.rng.next_u64();
                }
                let u = self.noise_table[(bits & NOISE_MASK) as usize];
                bits >>= NOISE_BITS;
                let slot = i % SPECKLE_BOX;
                box_sum += u - ring[slot];
                ring[slot] = u;
                if i + 1 < SPECKLE_BOX {
                    continue;
                }
                let s = i + 1 - SPECKLE_BOX;
                let (rho, fresh) = if s >= start {
                    (rho_bed, fresh_bed)
                } else {
                    (rho_water, fresh_water)
                };
                noise[s] = rho * noise[s] + fresh * (box_sum * 0.5);
            }
        }
        let level = p.water_level_grey as f32 * gain;
        let bed_level = level * brightness;
        let noise = &side_state.last_noise[..n];
        let out = &mut out[..n];
        // The water column and the ring-down.
        for s in 0..start {
            let mu = self.water[s] * gain + level * self.extra[s];
            out[s] = quantize(mu + (std0 + std_slope * mu) * noise[s]);
        }
        // The seabed from its first return.
        let m = n - start;
        let (water, extra, fade, shade) = (
            &self.water[start..n],
            &self.extra[start..n],
            &self.fade[start..n],
            &self.shade[start..n],
        );
        let (noise, out) = (&noise[start..n], &mut out[start..n]);
        let texture = &side_state.texture[..m];
        let (edge_decay, plateau_decay) = (&self.edge_decay[..m], &self.plateau_decay[..m]);
        let inv_rise = 1.0 / rise_samples;
        let ramp0 = start as f32 - first as f32 + 0.5;
        for d in 0..m {
            let ramp = ((ramp0 + d as f32) * inv_rise).min(1.0);
            let tex = (1.0 + texture_spread * texture[d]).max(0.0);
            let profile = edge0 * edge_decay[d] + plateau0 * plateau_decay[d];
            let mu = water[d] * gain
                + level * extra[d]
                + bed_level * profile * fade[d] * tex * shade[d] * ramp;
            out[d] = quantize(mu + (std0 + std_slope * mu) * noise[d]);
        }
    }

    /// Age the side's clutter and perhaps start a new streak within `range_m`.
    fn update_clutter(&mut self, k: usize, range_m: f64) {
        let p = &self.params;
        let list = &mut self.sides[k].clutter;
        list.retain_mut(|c| {
            c.range_m += c.drift_m;
            c.pings_left = c.pings_left.saturating_sub(1);
            c.pings_left > 0
        });
        if self.rng.random::<f64>() < p.clutter_rate_per_ping {
            let (lo, hi) = (
                p.clutter_range_m.0.min(range_m),
                p.clutter_range_m.1.min(range_m),
            );
            if hi > lo {
                let c = Clutter {
                    range_m: self.rng.random_range(lo..hi),
                    drift_m: 0.01 * self.rng.sample::<f64, _>(StandardNormal),
                    excess: self.rng.random_range(
                        p.clutter_excess.0.min(p.clutter_excess.1)
                            ..=p.clutter_excess.1.max(p.clutter_excess.0),
                    ),
                    pings_left: self.rng.random_range(
                        p.clutter_pings.0.max(1)..=p.clutter_pings.1.max(p.clutter_pings.0.max(1)),
                    ),
                };
                list.push(c);
            }
        }
    }

    /// Sample indices covering slant ranges [from, to).
    fn span(&self, from_m: f64, to_m: f64) -> (usize, usize) {
        let n = self.samples as f64;
        let a = (from_m / self.resolution_m).floor().clamp(0.0, n) as usize;
        let b = (to_m / self.resolution_m).ceil().clamp(0.0, n) as usize;
        (a, b.max(a))
    }

    fn add_point(&mut self, range_m: f64, level: f64, sigma_m: f64) {
        let res = self.resolution_m;
        let (a, b) = self.span(range_m - 3.0 * sigma_m - res, range_m + 3.0 * sigma_m + res);
        for i in a..b {
            let z = ((i as f64 + 0.5) * res - range_m) / sigma_m;
            self.extra[i] += (level * (-0.5 * z * z).exp()) as f32;
        }
    }

    fn add_span(&mut self, from_m: f64, to_m: f64, level: f64) {
        let (a, b) = self.span(from_m, to_m);
        for v in &mut self.extra[a..b] {
            *v += level as f32;
        }
    }

    fn multiply_shade(&mut self, from_m: f64, to_m: f64, keep: f64) {
        let (a, b) = self.span(from_m, to_m);
        for v in &mut self.shade[a..b] {
            *v *= keep as f32;
        }
    }
}
