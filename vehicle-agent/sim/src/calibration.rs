//! The calibrated sonar against SAM's real recording: a simulated waterfall flown over the
//! calibration farm (`scenarios/calibration/sam-algae-farm.toml`) with its annotations taken from
//! the sonar's own echoes, the comparison of its figures with the recording's (both measured by
//! [`crate::sidescan_stats`]) against stated tolerances, and the waterfall crops a person compares.
//!
//! Used by the calibration test and `vehicle-agent sim calibration`; the real side's figures come
//! from the vendored pings only, never from this module's simulation.

use std::io::Write;
use std::path::Path;

use hardware::Side;

use crate::scenario::{Scenario, ScenarioError, SonarModel};
use crate::sidescan_stats::targets::{brightest_near, buoy_smooth};
use crate::sidescan_stats::{
    measure, Annotations, ImageError, SideImage, SideStatistics, Statistics, Stretch, Waterfall,
};
use crate::sonar::calibrated::CalibratedParams;
use crate::sonar::echoes::Echo;
use crate::waterfall::{fly_pass, PassOptions, WaterfallError};

/// The calibration farm.
pub const SCENARIO_TOML: &str = include_str!("../scenarios/calibration/sam-algae-farm.toml");

/// The passes flown: (line, offset from the rope, m; positive puts the rope to port). Three with
/// the rope to port, one to starboard, as the recording sees its rope mostly to port.
pub const PASSES: [(usize, f64); 4] = [(1, 3.0), (2, 3.0), (3, -3.0), (4, 3.0)];
/// Line depth and propeller speed of the passes (SAM's inspection: 1 m, about 1 m/s).
pub const PASS_DEPTH_M: f64 = 1.0;
pub const PASS_RPM: f64 = 620.0;
/// A rope counts as seen from this many samples out (the ring-down before it) ...
const ROPE_FROM_SAMPLE: u32 = 20;
/// ... to this many samples before the seabed's first return.
const ROPE_BEFORE_SEABED: u32 = 20;
/// A rope this close to a buoy's return is not annotated (as the recording's uncertain stretches
/// beside buoys), samples.
const ROPE_CLEAR_OF_BUOY: u32 = 30;
/// Shortest stretch the rope's range figures are measured over, pings.
const MIN_STRETCH_PINGS: usize = 30;

/// A buoy's id and the side that saw it.
type BuoySide = (usize, Side);

/// Why the calibration could not run.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("calibration scenario: {0}")]
    Scenario(#[from] ScenarioError),
    #[error("calibration pass: {0}")]
    Pass(#[from] WaterfallError),
    #[error("calibration waterfall: {0}")]
    Image(#[from] ImageError),
    #[error("cannot write {path}: {problem}")]
    Io { path: String, problem: String },
    #[error("cannot encode {path}: {problem}")]
    Png { path: String, problem: String },
}

/// The model's constants as the calibration flies them: without missing pings, as the recording
/// has none in 4608 (a missing side halves a ping's level, and two in a run of 5000 pings would
/// double the ping-to-ping step's standard deviation the comparison checks).
pub fn as_recorded(calibration: &CalibratedParams) -> CalibratedParams {
    CalibratedParams {
        missing_ping_rate: 0.0,
        ..calibration.clone()
    }
}

/// The calibration farm with the given sonar model.
pub fn scenario(model: SonarModel) -> Result<Scenario, CalibrationError> {
    let mut s = Scenario::from_toml_str(SCENARIO_TOML)?;
    s.sonar.model = model;
    Ok(s)
}

/// The simulated waterfall of every pass (one run each) and its annotations from the echoes.
pub fn simulated(
    seed: u64,
    model: SonarModel,
    calibration: &CalibratedParams,
) -> Result<(Waterfall, Annotations), CalibrationError> {
    let scenario = scenario(model)?;
    let (mut port, mut starboard) = (Vec::new(), Vec::new());
    let mut runs = Vec::new();
    let mut rope: [Vec<Option<u32>>; 2] = [Vec::new(), Vec::new()];
    // Buoy echoes: (buoy id, side) -> (ping, first sample) of every ping that saw it.
    let mut buoy_pings: Vec<(BuoySide, Vec<(usize, usize)>)> = Vec::new();
    let mut samples = 0;
    let mut resolution_m = 0.0;
    for (k, &(line, offset_m)) in PASSES.iter().enumerate() {
        runs.push(rope[0].len());
        let opts = PassOptions {
            line,
            offset_m,
            depth_m: PASS_DEPTH_M,
            rpm: PASS_RPM,
            seed: seed.wrapping_mul(31).wrapping_add(k as u64),
            sonar_calibration: Some(as_recorded(calibration)),
            ..PassOptions::default()
        };
        fly_pass(&scenario, &opts, crate::PHYSICS_STEP_S, |world, row| {
            let ping = rope[0].len();
            let res = world.sonar().resolution_m();
            resolution_m = res;
            samples = row.port.len();
            let seabed = (world.truth().altitude_m() / res) as u32;
            for (s, side) in [(0, Side::Port), (1, Side::Starboard)] {
                let echoes = world.sonar().last_echoes(side);
                let buoys: Vec<u32> = echoes
                    .iter()
                    .filter_map(|e| match e {
                        Echo::Buoy { from_m, .. } => Some((from_m / res) as u32),
                        _ => None,
                    })
                    .collect();
                let nearest = echoes
                    .iter()
                    .filter_map(|e| match e {
                        Echo::Rope { range_m, .. } => Some(*range_m),
                        _ => None,
                    })
                    .fold(f64::INFINITY, f64::min);
                let sample = (nearest / res - 0.5).round();
                let seen = sample.is_finite()
                    && sample >= ROPE_FROM_SAMPLE as f64
                    && sample + (ROPE_BEFORE_SEABED as f64) < seabed as f64
                    && buoys
                        .iter()
                        .all(|b| b.abs_diff(sample as u32) > ROPE_CLEAR_OF_BUOY);
                rope[s].push(seen.then_some(sample as u32));
                for e in echoes {
                    if let Echo::Buoy { id, from_m, .. } = e {
                        let key = (*id, side);
                        let at = (ping, (from_m / res) as usize);
                        match buoy_pings.iter_mut().find(|(k, _)| *k == key) {
                            Some((_, list)) => list.push(at),
                            None => buoy_pings.push((key, vec![at])),
                        }
                    }
                }
            }
            port.extend(row.port.iter().map(|v| v * 255.0));
            starboard.extend(row.starboard.iter().map(|v| v * 255.0));
        })?;
        // A buoy seen on two passes is two buoys of the waterfall: split its pings by pass below.
    }
    let pings = rope[0].len();
    let _ = resolution_m;
    let waterfall = Waterfall::new(
        SideImage::new(pings, samples, port)?,
        SideImage::new(pings, samples, starboard)?,
        runs.clone(),
    )?;
    let mut notes = Annotations {
        rope,
        ..Annotations::default()
    };
    let run_of = |p: usize| waterfall.runs.partition_point(|r| *r <= p);
    for (s, side) in [(0, Side::Port), (1, Side::Starboard)] {
        let mut p = 0;
        while p < pings {
            if notes.rope[s][p].is_none() {
                p += 1;
                continue;
            }
            let first = p;
            while p + 1 < pings && notes.rope[s][p + 1].is_some() && run_of(p + 1) == run_of(first)
            {
                p += 1;
            }
            if p + 1 - first >= MIN_STRETCH_PINGS {
                notes.rope_stretches.push(Stretch {
                    side,
                    first,
                    last: p,
                });
            }
            p += 1;
        }
    }
    let smooth = [
        buoy_smooth(&waterfall.port),
        buoy_smooth(&waterfall.starboard),
    ];
    for ((_, side), list) in buoy_pings {
        let s = if side == Side::Port { 0 } else { 1 };
        // One buoy a pass: group the pings by run.
        let mut by_run: Vec<(usize, Vec<(usize, usize)>)> = Vec::new();
        for at in list {
            let r = run_of(at.0);
            match by_run.iter_mut().find(|(k, _)| *k == r) {
                Some((_, l)) => l.push(at),
                None => by_run.push((r, vec![at])),
            }
        }
        for (_, l) in by_run {
            let (ping, sample) = l[l.len() / 2];
            let (p, i) = brightest_near(&smooth[s], pings, samples, ping, sample);
            notes.buoys.push((p, side, i));
        }
    }
    notes.buoys.sort_by_key(|b| (b.0, b.2));
    Ok((waterfall, notes))
}

/// One figure compared: the recording's value on each side, the simulation's, and how far the
/// simulation may lie outside the span of the recording's sides.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub name: &'static str,
    /// Port and starboard of the recording (equal for figures of both sides together).
    pub real: [f64; 2],
    pub simulated: [f64; 2],
    pub tolerance: f64,
    /// Why the tolerance is what it is.
    pub why: &'static str,
}

impl Check {
    /// Whether both simulated sides lie within the recording's span widened by the tolerance.
    pub fn passes(&self) -> bool {
        let lo = self.real[0].min(self.real[1]) - self.tolerance;
        let hi = self.real[0].max(self.real[1]) + self.tolerance;
        self.simulated
            .iter()
            .all(|v| v.is_finite() && (lo..=hi).contains(v))
    }
}

type SideFigure = fn(&SideStatistics) -> f64;
type WholeFigure = fn(&Statistics) -> f64;

/// Tolerance reasons, shared by several checks.
const WHY_SIDES: &str = "twice the recording's own port-starboard difference, at least the statistic's spread between halves of the recording";
const WHY_LEVEL: &str = "grey levels depend on the sonar's gain setting; 10 % of the level";
const WHY_SHAPE: &str = "a tenth of the way from the recording's value to the ideal model's";

/// The figures compared, each side's (name, figure, tolerance, why).
const SIDE_CHECKS: [(&str, SideFigure, f64, &str); 22] = [
    (
        "water column mean, grey",
        |s| s.water_column.mean,
        4.4,
        WHY_LEVEL,
    ),
    (
        "water column std/mean",
        |s| s.water_column.std_over_mean,
        0.03,
        WHY_SIDES,
    ),
    (
        "water column std/mean, block-normalised",
        |s| s.water_column_block_normalised.std_over_mean,
        0.025,
        WHY_SIDES,
    ),
    (
        "water column correlation, range lag 1",
        |s| s.water_column_correlation.range_lag_1,
        0.06,
        WHY_SIDES,
    ),
    (
        "water column correlation, range lag 2",
        |s| s.water_column_correlation.range_lag_2,
        0.08,
        WHY_SIDES,
    ),
    (
        "water column correlation, range lag 5",
        |s| s.water_column_correlation.range_lag_5,
        0.08,
        WHY_SIDES,
    ),
    (
        "water column correlation, ping lag 1",
        |s| s.water_column_correlation.track_lag_1,
        0.08,
        WHY_SIDES,
    ),
    (
        "seabed over water column, mean level",
        |s| s.seabed_over_water_mean,
        0.12,
        WHY_SHAPE,
    ),
    (
        "seabed std/mean",
        |s| s.seabed.std_over_mean,
        0.05,
        WHY_SIDES,
    ),
    (
        "seabed std/mean, block-normalised",
        |s| s.seabed_block_normalised.std_over_mean,
        0.03,
        WHY_SIDES,
    ),
    (
        "seabed correlation, range lag 1",
        |s| s.seabed_correlation.range_lag_1,
        0.08,
        WHY_SIDES,
    ),
    (
        "seabed correlation, range lag 5",
        |s| s.seabed_correlation.range_lag_5,
        0.12,
        WHY_SIDES,
    ),
    (
        "seabed correlation, ping lag 1",
        |s| s.seabed_correlation.track_lag_1,
        0.12,
        WHY_SIDES,
    ),
    (
        "first return contrast per ping, median",
        |s| s.first_return.per_ping_seabed_over_water.median,
        0.12,
        WHY_SHAPE,
    ),
    (
        "first return contrast per ping, p10",
        |s| s.first_return.per_ping_seabed_over_water.p10,
        0.1,
        WHY_SHAPE,
    ),
    (
        "first return contrast per ping, p90",
        |s| s.first_return.per_ping_seabed_over_water.p90,
        0.2,
        WHY_SHAPE,
    ),
    (
        "first return 10-90 % rise in 9-ping groups, median samples",
        |s| s.first_return.rise_10_90_samples_9_ping_groups.median,
        5.0,
        WHY_SHAPE,
    ),
    (
        "first return, aligned mean 5 samples in over the water",
        |s| first_return_jump(s),
        0.15,
        WHY_SHAPE,
    ),
    (
        "ring-down at sample 0 over the water column",
        |s| s.ring_down.sample_0_over_water,
        0.5,
        WHY_SHAPE,
    ),
    (
        "ring-down at sample 8 over the water column",
        |s| s.ring_down.sample_8_over_water,
        0.25,
        WHY_SHAPE,
    ),
    (
        "ring-down at sample 20 over the water column",
        |s| s.ring_down.sample_20_over_water,
        0.15,
        WHY_SHAPE,
    ),
    (
        "ring-down at sample 40 over the water column",
        |s| s.ring_down.sample_40_over_water,
        0.1,
        WHY_SHAPE,
    ),
];

/// Rope figures: each side's.
const ROPE_CHECKS: [(&str, SideFigure, f64, &str); 4] = [
    (
        "rope peak over its surroundings, median",
        |s| s.rope.peak_over_local_median.median,
        0.12,
        WHY_SIDES,
    ),
    (
        "rope peak over its surroundings, p10",
        |s| s.rope.peak_over_local_median.p10,
        0.1,
        WHY_SIDES,
    ),
    (
        "rope peak over its surroundings, p90",
        |s| s.rope.peak_over_local_median.p90,
        0.2,
        WHY_SIDES,
    ),
    (
        "rope: share of pings SAM's ratio reaches 1.55",
        |s| s.rope.share_at_least_1_55,
        0.1,
        WHY_SIDES,
    ),
];

/// Figures of both sides together.
const WHOLE_CHECKS: [(&str, WholeFigure, f64, &str); 9] = [
    (
        "rope width at half height, median samples",
        |s| s.rope_width_at_half_height_samples.median,
        1.0,
        "one sample: widths are whole samples",
    ),
    (
        "buoy 5x5 peak over its neighbourhood, median",
        |s| s.buoy_peak_over_background.median,
        0.3,
        "the recording's six buoys span 1.98-2.40",
    ),
    (
        "ping-to-ping level change, median %",
        |s| s.gain.ping_to_ping_step_abs_median_pct,
        0.4,
        "half the recording's figure",
    ),
    (
        "ping-to-ping log level step, std",
        |s| s.gain.ping_to_ping_log_step_std,
        0.008,
        "half the recording's figure",
    ),
    (
        "level over its 101-ping running median, p1",
        |s| s.gain.ratio_to_running_median_p01,
        0.02,
        "a third of its distance from 1",
    ),
    (
        "level over its 101-ping running median, p99",
        |s| s.gain.ratio_to_running_median_p99,
        0.02,
        "a third of its distance from 1",
    ),
    (
        "port over starboard level, p10",
        |s| s.gain.port_over_starboard_level.p10,
        0.03,
        "half its distance from 1",
    ),
    (
        "port over starboard level, p90",
        |s| s.gain.port_over_starboard_level.p90,
        0.03,
        "half its distance from 1",
    ),
    (
        "rope range about its moving mean (stretches of 200+ pings), mean std",
        rope_waviness,
        0.5,
        "the recording's long stretches span 1.28-2.34",
    ),
];

/// The first return's aligned mean profile 5 samples past the reference, over its water level.
fn first_return_jump(s: &SideStatistics) -> f64 {
    let f = &s.first_return;
    f.mean_profile_every_5_samples_from_minus_30
        .get(7)
        .copied()
        .unwrap_or(0.0)
        / f.mean_water_level.max(1e-9)
}

/// Mean waviness of the rope's range about its moving mean over the stretches of 200 pings or more.
fn rope_waviness(s: &Statistics) -> f64 {
    let long: Vec<f64> = s
        .rope_range
        .iter()
        .filter(|r| r.range.pings >= 200)
        .map(|r| r.range.waviness_std_about_moving_mean)
        .collect();
    crate::sidescan_stats::numeric::mean(&long)
}

/// Every check of the simulation's figures against the recording's.
pub fn compare(real: &Statistics, sim: &Statistics) -> Vec<Check> {
    let mut out = Vec::new();
    for (name, f, tolerance, why) in SIDE_CHECKS.iter().chain(ROPE_CHECKS.iter()) {
        out.push(Check {
            name,
            real: [f(&real.port), f(&real.starboard)],
            simulated: [f(&sim.port), f(&sim.starboard)],
            tolerance: *tolerance,
            why,
        });
    }
    for (name, f, tolerance, why) in WHOLE_CHECKS.iter() {
        out.push(Check {
            name,
            real: [f(real); 2],
            simulated: [f(sim); 2],
            tolerance: *tolerance,
            why,
        });
    }
    out
}

/// The checks as a table for people.
pub fn table(checks: &[Check]) -> String {
    let mut s = format!(
        "{:<70} {:>15} {:>15} {:>9}  {}\n",
        "figure", "real port/stbd", "sim port/stbd", "tolerance", "ok"
    );
    for c in checks {
        let pair = |v: [f64; 2]| {
            if v[0] == v[1] {
                format!("{:.3}", v[0])
            } else {
                format!("{:.3}/{:.3}", v[0], v[1])
            }
        };
        s += &format!(
            "{:<70} {:>15} {:>15} {:>9.3}  {}\n",
            c.name,
            pair(c.real),
            pair(c.simulated),
            c.tolerance,
            if c.passes() { "yes" } else { "NO" }
        );
    }
    s
}

/// Pings and samples of each side of the crops a person compares.
pub const CROP_PINGS: usize = 600;
pub const CROP_SAMPLES: usize = 450;
/// The recording's crop starts here (the port rope 30-54 samples out, a buoy at 2572).
pub const REAL_CROP_FIRST_PING: usize = 2100;
/// The simulation's crop starts this far into its first pass.
pub const SIM_CROP_FIRST_PING: usize = 150;

/// Write `real.png`, `simulated.png` and `comparison.png` (both, real on the left) into `dir`:
/// the same number of pings and samples from nadir, port on the left, grey levels as stored.
pub fn write_crops(real: &Waterfall, sim: &Waterfall, dir: &Path) -> Result<(), CalibrationError> {
    let crop = |w: &Waterfall, first: usize| {
        let first = first.min(w.pings().saturating_sub(CROP_PINGS));
        let rows = CROP_PINGS.min(w.pings());
        let n = CROP_SAMPLES.min(w.port.samples());
        let mut data = Vec::with_capacity(rows * 2 * n);
        for p in first..first + rows {
            data.extend(
                w.port.row(p)[..n]
                    .iter()
                    .rev()
                    .map(|v| v.clamp(0.0, 255.0) as u8),
            );
            data.extend(
                w.starboard.row(p)[..n]
                    .iter()
                    .map(|v| v.clamp(0.0, 255.0) as u8),
            );
        }
        (2 * n, rows, data)
    };
    let (wr, hr, real_px) = crop(real, REAL_CROP_FIRST_PING);
    let (ws, hs, sim_px) = crop(sim, SIM_CROP_FIRST_PING);
    write_png(&dir.join("real.png"), wr, hr, &real_px)?;
    write_png(&dir.join("simulated.png"), ws, hs, &sim_px)?;
    const GAP: usize = 8;
    let (w, h) = (wr + GAP + ws, hr.max(hs));
    let mut both = vec![255u8; w * h];
    for y in 0..h {
        if y < hr {
            both[y * w..y * w + wr].copy_from_slice(&real_px[y * wr..(y + 1) * wr]);
        }
        if y < hs {
            both[y * w + wr + GAP..(y + 1) * w].copy_from_slice(&sim_px[y * ws..(y + 1) * ws]);
        }
    }
    write_png(&dir.join("comparison.png"), w, h, &both)
}

fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    data: &[u8],
) -> Result<(), CalibrationError> {
    let io = |e: std::io::Error| CalibrationError::Io {
        path: path.display().to_string(),
        problem: e.to_string(),
    };
    let enc = |e: png::EncodingError| CalibrationError::Png {
        path: path.display().to_string(),
        problem: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut out = std::io::BufWriter::new(file);
    let mut encoder = png::Encoder::new(&mut out, width as u32, height as u32);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(enc)?;
    writer.write_image_data(data).map_err(enc)?;
    writer.finish().map_err(enc)?;
    out.flush().map_err(io)
}

/// Measure both sides: the recording (from `dir`) and the simulation of `seed`.
pub fn run(
    recording_dir: &Path,
    seed: u64,
    calibration: &CalibratedParams,
) -> Result<(Statistics, Statistics, Waterfall, Waterfall), CalibrationRunError> {
    let (real_w, real_notes) = crate::recording::load(recording_dir)?;
    let (sim_w, sim_notes) = simulated(seed, SonarModel::Calibrated, calibration)?;
    Ok((
        measure(&real_w, &real_notes),
        measure(&sim_w, &sim_notes),
        real_w,
        sim_w,
    ))
}

/// Why [`run`] failed: the recording or the simulation.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationRunError {
    #[error(transparent)]
    Recording(#[from] crate::recording::RecordingError),
    #[error(transparent)]
    Simulation(#[from] CalibrationError),
}
