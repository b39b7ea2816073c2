//! `vehicle-agent simulate`: one whole mission of the full stack against the simulator, as fast as
//! the CPU allows, no network; writes the JSON report (and, with `--log-dir`, the report and a CSV
//! track; the LSF mission log is wired there by the logbook) and prints a short summary.

use std::path::PathBuf;

use anyhow::Context;

use sim::scenario::SonarModel;
use sim::Scenario;

use autonomy::brain::DetectorKind;

use crate::harness::run::{default_config, run_mission, RunOptions};

/// Arguments of `vehicle-agent simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// A built-in scenario (kristineberg, small-farm, commercial) or a scenario TOML file.
    #[arg(long)]
    pub scenario: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the JSON report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write the report, a CSV track, the after-action scene (scene.json) and the IMC log
    /// (Data.lsf.gz) into this directory.
    #[arg(long)]
    pub log_dir: Option<PathBuf>,
    /// Shift the operator's farm prior north/east by this much, m (tests the mapping).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub prior_offset_n_m: f64,
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub prior_offset_e_m: f64,
    /// Turn the operator's farm prior by this much, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub prior_heading_error_deg: f64,
    /// No progress line on the terminal.
    #[arg(long)]
    pub quiet: bool,
    /// The sidescan's intensity model (`ideal` or `calibrated`), instead of the scenario's
    /// `[sonar] model`.
    #[arg(long)]
    pub sonar: Option<SonarModel>,
    /// The brain's sidescan detector: `per-ping` (the default) or `tracker` (the waterfall
    /// tracker, decisions 30 pings late placed with their own ping's pose).
    #[arg(long, value_enum, default_value_t = Detector::PerPing)]
    pub detector: Detector,
}

/// The brain's sidescan detector, on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Detector {
    PerPing,
    Tracker,
}

/// Run the `simulate` command.
pub fn simulate(args: SimulateArgs) -> anyhow::Result<()> {
    let mut scenario =
        Scenario::load(&args.scenario).with_context(|| format!("--scenario {}", args.scenario))?;
    scenario.prior.offset_n_m += args.prior_offset_n_m;
    scenario.prior.offset_e_m += args.prior_offset_e_m;
    scenario.prior.heading_error_deg += args.prior_heading_error_deg;
    if let Some(model) = args.sonar {
        scenario.sonar.model = model;
    }
    if let Some(dir) = &args.log_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("--log-dir {}", dir.display()))?;
    }
    let options = RunOptions {
        progress: !args.quiet,
        track_csv: args.log_dir.as_ref().map(|d| d.join("track.csv")),
        mission_log: args.log_dir.clone(),
        scene_json: args.log_dir.as_ref().map(|d| d.join("scene.json")),
        config: (args.detector == Detector::Tracker).then(|| {
            let mut cfg = default_config(&scenario);
            cfg.sidescan_detector = DetectorKind::Tracker;
            cfg
        }),
        ..RunOptions::default()
    };
    let report = run_mission(&scenario, args.seed, options);
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &args.report {
        std::fs::write(path, &json).with_context(|| format!("--report {}", path.display()))?;
    }
    if let Some(dir) = &args.log_dir {
        let path = dir.join("report.json");
        std::fs::write(&path, &json).with_context(|| format!("writing {}", path.display()))?;
    }
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    println!(
        "{} seed {}: {:?} in {:.0} s sim / {:.2} s wall ({:.0}x); lines {}/{} inspected, xtrack rms {} m, depth rms {} m; buoys {}/{} mapped, rmse {} m (shape: {} matched, rmse {} m, offset {} m); nav error max {:.2} m final {:.2} m; emergencies {}",
        report.scenario,
        report.seed,
        report.outcome,
        report.sim_time_s,
        report.wall_time_s,
        report.speedup,
        report.lines_inspected,
        report.lines_total,
        opt(report.xtrack_rms_m),
        opt(report.depth_rms_m),
        report.buoys_mapped,
        report.buoys_total,
        opt(report.buoy_rmse_m),
        report.buoys_mapped_aligned,
        opt(report.buoy_rmse_aligned_m),
        opt(report.map_offset_m),
        report.nav_error_max_m,
        report.nav_error_final_m,
        report.emergencies.iter().map(|e| format!("{:.1} s: {}", e.t_s, e.reason)).collect::<Vec<_>>().join("; ")
    );
    Ok(())
}
