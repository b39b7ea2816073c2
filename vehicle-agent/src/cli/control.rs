//! `vehicle-agent control ...`: guidance and control tools. The shell around `fig14`: it runs
//! the closed loop and writes the PNGs; the drawing and the run live in the functional core.

use std::path::PathBuf;

use anyhow::Context;

use crate::closed_loop::fig14::{fig14_plots, run_fig14, run_fig14_sim};
use crate::plot::render_png;

/// Control subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum ControlCommand {
    /// Fly a waypoint pattern and plot heading and depth against their set-points (the
    /// paper's Figure 14), with the moments the waypoint changed.
    Fig14 {
        /// Directory for heading.png and depth.png (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Seed of the sensor noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Fly on the simple test plant (`control::plant`) instead of the simulator.
        #[arg(long)]
        plant: bool,
    },
}

impl ControlCommand {
    /// Run the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            ControlCommand::Fig14 { out, seed, plant } => {
                let log = if plant {
                    run_fig14(seed)
                } else {
                    run_fig14_sim(seed)
                }
                .context("building the Figure 14 path")?;
                std::fs::create_dir_all(&out)
                    .with_context(|| format!("creating {}", out.display()))?;
                let (heading, depth) = fig14_plots(&log);
                for (name, plot) in [("heading.png", heading), ("depth.png", depth)] {
                    let path = out.join(name);
                    let bytes = render_png(&plot).with_context(|| format!("rendering {name}"))?;
                    std::fs::write(&path, bytes)
                        .with_context(|| format!("writing {}", path.display()))?;
                    println!("wrote {}", path.display());
                }
                let n = log.samples.len().max(1) as f64;
                let xtrack_rms = (log
                    .samples
                    .iter()
                    .map(|s| s.cross_track_true_m.powi(2))
                    .sum::<f64>()
                    / n)
                    .sqrt();
                println!(
                    "flew on the {} {:.0} s, path {:.1} m, {} waypoint changes, finished: {}, true cross-track RMS {:.2} m",
                    if plant { "test plant" } else { "simulator" },
                    log.samples.last().map_or(0.0, |s| s.t_s),
                    log.path.length_m(),
                    log.waypoint_changes_s.len(),
                    log.finished,
                    xtrack_rms
                );
                Ok(())
            }
        }
    }
}
