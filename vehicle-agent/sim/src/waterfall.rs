//! Sidescan waterfall pictures: a simulated straight pass along a line (steered by the truth-driven
//! test harness) rendered as a grey PNG, port on the left, starboard on the right, first ping on top.
//!
//! For people looking at the simulated sonar; nothing in the autonomy uses it.

use std::io::Write;

use super::harness::HarnessAutopilot;
use super::scenario::Scenario;
use super::sonar::calibrated::CalibratedParams;
use super::world::SimWorld;
use hardware::{Hardware, SensorReading, Side};

/// Why a waterfall could not be made.
#[derive(Debug, thiserror::Error)]
pub enum WaterfallError {
    #[error("line {line} does not exist (the scenario has {lines} lines)")]
    NoSuchLine { line: usize, lines: usize },
    #[error("the pass produced no sonar pings")]
    NoPings,
    #[error("cannot write the PNG: {0}")]
    Png(#[from] png::EncodingError),
    #[error("cannot write {path}: {problem}")]
    Io { path: String, problem: String },
}

/// How to fly the pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PassOptions {
    pub line: usize,
    /// Lateral offset from the rope, positive to the right looking along the line.
    pub offset_m: f64,
    pub depth_m: f64,
    pub rpm: f64,
    /// Start this far before the line's first buoy and stop as far past its last.
    pub lead_m: f64,
    pub seed: u64,
    /// The calibrated sonar's constants, when the scenario's model is `calibrated` and they
    /// differ from the defaults.
    pub sonar_calibration: Option<CalibratedParams>,
}

impl Default for PassOptions {
    fn default() -> Self {
        PassOptions {
            line: 0,
            offset_m: 5.0,
            depth_m: 1.5,
            rpm: 620.0,
            lead_m: 10.0,
            seed: 1,
            sonar_calibration: None,
        }
    }
}

/// One row of the waterfall.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterfallRow {
    pub t_s: f64,
    pub port: Vec<f32>,
    pub starboard: Vec<f32>,
}

/// Fly a straight pass along a line and collect every ping pair.
pub fn simulate_pass(
    scenario: &Scenario,
    opts: &PassOptions,
) -> Result<Vec<WaterfallRow>, WaterfallError> {
    let mut rows = Vec::new();
    fly_pass(scenario, opts, 0.1, |_, row| rows.push(row))?;
    if rows.is_empty() {
        return Err(WaterfallError::NoPings);
    }
    Ok(rows)
}

/// Fly a straight pass along a line, stepping the world `step_s` at a time, and hand every ping
/// pair to `on_pair` with the world as it was just after the pair's starboard ping was polled.
pub fn fly_pass(
    scenario: &Scenario,
    opts: &PassOptions,
    step_s: f64,
    mut on_pair: impl FnMut(&SimWorld, WaterfallRow),
) -> Result<(), WaterfallError> {
    let lines = scenario.farm.lines;
    if opts.line >= lines {
        return Err(WaterfallError::NoSuchLine {
            line: opts.line,
            lines,
        });
    }
    // Start the vehicle on the pass, before the line, heading along it.
    let probe = SimWorld::new(scenario, opts.seed);
    let rope = probe
        .truth()
        .farm
        .rope(opts.line)
        .ok_or(WaterfallError::NoSuchLine {
            line: opts.line,
            lines,
        })?;
    let (first, last) = match (rope.points.first(), rope.points.last()) {
        (Some(a), Some(b)) => (*a, *b),
        _ => {
            return Err(WaterfallError::NoSuchLine {
                line: opts.line,
                lines,
            })
        }
    };
    let heading = (last.east_m - first.east_m).atan2(last.north_m - first.north_m);
    let (dn, de) = (heading.cos(), heading.sin());
    let (rn, re) = (-heading.sin(), heading.cos());
    let mut start = scenario.clone();
    start.vehicle.start_n_m = first.north_m - opts.lead_m * dn + opts.offset_m * rn;
    start.vehicle.start_e_m = first.east_m - opts.lead_m * de + opts.offset_m * re;
    start.vehicle.start_depth_m = opts
        .depth_m
        .clamp(0.0, scenario.environment.seabed_depth_m - 1.0);
    start.vehicle.start_heading_deg = heading.to_degrees();
    let mut world = SimWorld::new(&start, opts.seed);
    if let Some(c) = &opts.sonar_calibration {
        world.set_sonar_calibration(c.clone());
    }
    let pilot = HarnessAutopilot {
        depth_m: opts.depth_m,
        rpm: opts.rpm,
        ..HarnessAutopilot::new(opts.line, opts.offset_m)
    };
    let length = rope.length_m();
    let mut readings = Vec::new();
    let mut pending_port: Option<(f64, Vec<f32>)> = None;
    // Generous time limit: the pass at 0.3 m/s or more.
    let limit_s = (length + 2.0 * opts.lead_m) / 0.3 + 60.0;
    while world.now_s() < limit_s {
        if let Some(cmd) = pilot.command(world.truth()) {
            world.actuate(&cmd);
        }
        world.step(step_s);
        world.poll(&mut readings);
        for r in readings.drain(..) {
            if let SensorReading::Sonar(ping) = r.reading {
                match ping.side {
                    Side::Port => pending_port = Some((r.t_s, ping.samples)),
                    Side::Starboard => {
                        if let Some((t_s, port)) = pending_port.take() {
                            let row = WaterfallRow {
                                t_s,
                                port,
                                starboard: ping.samples,
                            };
                            on_pair(&world, row);
                        }
                    }
                }
            }
        }
        let pose = world.truth().pose;
        let (along, _) = rope.offset(pose.north_m, pose.east_m);
        if along > length + opts.lead_m {
            break;
        }
    }
    Ok(())
}

/// Grey level of an intensity: a fixed gain and a gamma that opens up the dark water column.
fn grey(v: f32) -> u8 {
    const DISPLAY_WHITE: f32 = 0.8;
    const GAMMA: f32 = 0.6;
    ((v / DISPLAY_WHITE).clamp(0.0, 1.0).powf(GAMMA) * 255.0 + 0.5) as u8
}

/// Write the rows as an 8-bit grey PNG: port (far to near), then starboard (near to far).
pub fn write_png<W: Write>(rows: &[WaterfallRow], out: W) -> Result<(), WaterfallError> {
    let width = rows
        .iter()
        .map(|r| r.port.len() + r.starboard.len())
        .max()
        .unwrap_or(0);
    if rows.is_empty() || width == 0 {
        return Err(WaterfallError::NoPings);
    }
    let mut encoder = png::Encoder::new(out, width as u32, rows.len() as u32);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    let mut data = Vec::with_capacity(width * rows.len());
    for row in rows {
        let start = data.len();
        data.extend(row.port.iter().rev().map(|&v| grey(v)));
        data.extend(row.starboard.iter().map(|&v| grey(v)));
        data.resize(start + width, 0);
    }
    writer.write_image_data(&data)?;
    writer.finish()?;
    Ok(())
}

/// Simulate a pass and write its waterfall to `path`; returns the number of rows.
pub fn write_waterfall(
    scenario: &Scenario,
    opts: &PassOptions,
    path: &std::path::Path,
) -> Result<usize, WaterfallError> {
    let rows = simulate_pass(scenario, opts)?;
    let io = |e: std::io::Error| WaterfallError::Io {
        path: path.display().to_string(),
        problem: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut buffered = std::io::BufWriter::new(file);
    write_png(&rows, &mut buffered)?;
    buffered.flush().map_err(io)?;
    Ok(rows.len())
}
