//! `vehicle-agent sim ...`: simulator tools for people: sidescan waterfall pictures, the list of
//! built-in scenarios, a checker for scenario files and the vehicle's performance figures.

use std::path::PathBuf;

use anyhow::Context;

use sim::dynamics::{min_turn_radius_m, steady_speed_mps, VehicleParams};
use sim::scenario::Scenario;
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
            } => {
                let s = Scenario::load(&scenario)?;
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
