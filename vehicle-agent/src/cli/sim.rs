//! `vehicle-agent sim ...`: simulator tools for people: sidescan waterfall pictures, the sonar's
//! calibration against SAM's real recording, the list of built-in scenarios, a checker for
//! scenario files and the vehicle's performance figures.

use std::path::PathBuf;

use anyhow::Context;

use sim::calibration;
use sim::dynamics::{min_turn_radius_m, steady_speed_mps, VehicleParams};
use sim::scenario::{Scenario, SonarModel};
use sim::sonar::calibrated::CalibratedParams;
use sim::waterfall::{write_waterfall, PassOptions};

/// Simulator subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// Fly a simulated straight pass along a line and write its sidescan waterfall as a PNG.
    Waterfall {
        /// Built-in scenario name or path to a scenario TOML file.
        #[arg(long, default_value = "kristineberg")]
        scenario: String,
        /// Line to follow (0 = the farm's first line).
        #[arg(long, default_value_t = 0)]
        line: usize,
        /// Lateral offset from the rope, m (positive: right of the rope looking along the line).
        #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
        offset_m: f64,
        /// Depth of the pass, m.
        #[arg(long, default_value_t = 1.5)]
        depth_m: f64,
        /// Propeller speed, rpm (620 rpm is about 1 m/s).
        #[arg(long, default_value_t = 620.0)]
        rpm: f64,
        /// Random seed of the world.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output PNG.
        #[arg(long, default_value = "waterfall.png")]
        out: PathBuf,
        /// The sidescan's intensity model (`ideal` or `calibrated`), instead of the scenario's.
        #[arg(long)]
        sonar: Option<SonarModel>,
    },
    /// Compare the calibrated sonar with SAM's real recording: print every figure of both with
    /// its tolerance, write real.png, simulated.png and comparison.png (waterfall crops).
    Calibration {
        /// Directory for the PNGs.
        #[arg(long, default_value = "calibration")]
        out: PathBuf,
        /// Seed of the simulated passes.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The recording's directory (default: the vendored testdata/sidescan/sam-algae-farm).
        #[arg(long)]
        recording: Option<PathBuf>,
        /// Also write both sides' full figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// List the built-in scenarios.
    Scenarios,
    /// Print the simulated vehicle's steady speeds and minimum turn radius.
    Vehicle,
    /// Validate a scenario file; prints the key and the problem if it is bad.
    Check {
        /// Path to a scenario TOML file (or a built-in name).
        file: String,
    },
}

impl SimCommand {
    /// Run the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            SimCommand::Waterfall {
                scenario,
                line,
                offset_m,
                depth_m,
                rpm,
                seed,
                out,
                sonar,
            } => {
                let mut s = Scenario::load(&scenario)?;
                if let Some(model) = sonar {
                    s.sonar.model = model;
                }
                let opts = PassOptions {
                    line,
                    offset_m,
                    depth_m,
                    rpm,
                    seed,
                    ..PassOptions::default()
                };
                let rows = write_waterfall(&s, &opts, &out)
                    .with_context(|| format!("waterfall of {scenario}"))?;
                println!(
                    "wrote {} ({} pings per side, {} samples over {} m)",
                    out.display(),
                    rows,
                    s.sonar.samples,
                    s.sonar.range_m
                );
                Ok(())
            }
            SimCommand::Calibration {
                out,
                seed,
                recording,
                json,
            } => {
                let dir = recording.unwrap_or_else(sim::recording::default_dir);
                let (real, simulated, real_w, sim_w) =
                    calibration::run(&dir, seed, &CalibratedParams::default())
                        .with_context(|| format!("calibration against {}", dir.display()))?;
                let checks = calibration::compare(&real, &simulated);
                print!("{}", calibration::table(&checks));
                let failed = checks.iter().filter(|c| !c.passes()).count();
                println!(
                    "{} of {} figures within tolerance ({} real pings, {} simulated)",
                    checks.len() - failed,
                    checks.len(),
                    real.pings,
                    simulated.pings
                );
                std::fs::create_dir_all(&out)
                    .with_context(|| format!("--out {}", out.display()))?;
                calibration::write_crops(&real_w, &sim_w, &out)?;
                println!(
                    "wrote {}/real.png, simulated.png, comparison.png",
                    out.display()
                );
                if let Some(path) = json {
                    let text = serde_json::to_string_pretty(&serde_json::json!({
                        "real": real,
                        "simulated": simulated,
                    }))?;
                    std::fs::write(&path, text)
                        .with_context(|| format!("--json {}", path.display()))?;
                }
                Ok(())
            }
            SimCommand::Scenarios => {
                for name in Scenario::builtin_names() {
                    if let Some(s) = Scenario::builtin(name) {
                        let f = &s.farm;
                        println!(
                            "{name}: {} lines of {} m, {} m apart, heading {} deg, ropes at {} m, seabed {} m",
                            f.lines, f.line_length_m, f.spacing_m, f.heading_deg, f.rope_depth_m, s.environment.seabed_depth_m
                        );
                    }
                }
                Ok(())
            }
            SimCommand::Vehicle => {
                let p = VehicleParams::default();
                for rpm in [300.0, 600.0, 1000.0, 1525.0, 2000.0] {
                    println!(
                        "{rpm:>6} rpm: {:.2} m/s, min turn radius {:.1} m",
                        steady_speed_mps(&p, rpm),
                        min_turn_radius_m(&p, rpm)
                    );
                }
                Ok(())
            }
            SimCommand::Check { file } => {
                let s = Scenario::load(&file)?;
                println!(
                    "{file}: ok (scenario {:?}, {} lines, {} faults)",
                    s.name,
                    s.farm.lines,
                    s.faults.len()
                );
                Ok(())
            }
        }
    }
}
