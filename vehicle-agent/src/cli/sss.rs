//! `vehicle-agent sss ...`: sidescan perception on recorded data (the imperative shell: file IO,
//! printing, timing). The algorithms live in the sibling modules and never do IO themselves.

use crate::sss_evaluate::{evaluate, render_text, EvaluateOptions};
use anyhow::{bail, Context};
use autonomy::perception::changepoint::{window_changepoint, RUPTURES_DEFAULT_JUMP};
use autonomy::perception::detector::SidescanDetector;
use hardware::{Side, SonarPing};
use sim::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Sidescan subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SssCommand {
    /// Print, per input line, the change point ruptures' Window(width=W, model="l2", jump=J)
    /// .fit(signal).predict(n_bkps=1)[0] returns (the line's length when there is none).
    Changepoints {
        /// Full window 2t, as ruptures' `width`.
        #[arg(long)]
        width: usize,
        /// Sub-sampling step; ruptures' default is 5 (Kelpie's detector uses 1).
        #[arg(long, default_value_t = RUPTURES_DEFAULT_JUMP)]
        jump: usize,
        /// CSV file: one signal per line, comma-separated numbers.
        #[arg(long)]
        input: PathBuf,
    },
    /// Detect seabed, rope and buoys; print one JSON line per detection. A real recording (SAM's
    /// waterfall PNG or CSV, or an XTF file) goes through the on-board waterfall tracker; a CSV
    /// of `port|starboard,s0,s1,...` lines through the per-ping change-point detector.
    Detect {
        /// A `.png`/`.csv` waterfall (2000 columns, row 0 newest), an `.xtf` file, or a CSV of
        /// `port|starboard,s0,s1,...` lines.
        #[arg(long)]
        input: PathBuf,
        /// Slant range the samples of `side,...` lines cover, m (resolution = range / samples).
        #[arg(long, default_value_t = 50.0)]
        range_m: f64,
        /// For a recording: print the sidescan scorer's CSV (ping,side,seabed,rope,buoy_start,
        /// buoy_end) instead of JSON lines.
        #[arg(long)]
        csv: bool,
    },
    /// Draw a recording (SAM waterfall PNG/CSV or XTF) one row a ping with the tracker's seabed
    /// (green), rope (red) and buoys (yellow boxes) over it.
    Waterfall {
        #[arg(long)]
        input: PathBuf,
        /// PNG to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Score the on-board tracker and the seed's per-ping detector (the Python peer) on the SAM
    /// waterfall against its hand-marked fixtures; print the table side by side.
    Compare {
        /// The SAM development waterfall (the fixtures count its rows).
        #[arg(
            long,
            default_value = "testdata/sidescan/sam-algae-farm/pings-rows3000-7607.png"
        )]
        input: PathBuf,
        /// Python with the peers (default: $KELPIE_PYTHON, then .venv/bin/python3).
        #[arg(long)]
        python: Option<PathBuf>,
        /// Print both scorers' JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Time Kelpie against the Python peers (ruptures, scikit-learn) on the same inputs and
    /// print a table of times, ratios and accuracy. Run with --release for real figures.
    Bench {
        /// Python with ruptures and scikit-learn (default: $KELPIE_PYTHON, then .venv/bin/python3).
        #[arg(long)]
        python: Option<PathBuf>,
        /// Fewer and shorter inputs (for a smoke test).
        #[arg(long)]
        quick: bool,
    },
    /// Fly simulated straight passes along every line (both sides, at the standoff) and one
    /// circuit round the farm; score rope detection per pass and the buoy map against the truth.
    Evaluate {
        /// Built-in scenario name or path to a scenario TOML file.
        #[arg(long, default_value = "kristineberg")]
        scenario: String,
        /// World seed (farm shape and sonar noise).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print the evaluation as JSON.
        #[arg(long)]
        json: bool,
        /// Constant navigation error added to the pose perception sees, "north,east" in m.
        #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
        nav_offset_m: Option<[f64; 2]>,
        /// Circuit distance outside the prior farm (default: the autonomy's survey margin), m.
        #[arg(long, allow_negative_numbers = true)]
        margin_m: Option<f64>,
        /// Circuit depth (default: the autonomy's survey depth), m.
        #[arg(long)]
        survey_depth_m: Option<f64>,
        /// Circuit speed (default: the inspection speed), m/s.
        #[arg(long)]
        survey_speed_mps: Option<f64>,
    },
}

impl SssCommand {
    /// Run the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            SssCommand::Changepoints { width, jump, input } => {
                let text = read(&input)?;
                let stdout = std::io::stdout();
                let mut out = stdout.lock();
                for (n, line) in numbered_lines(&text) {
                    let signal = parse_numbers(line, n)?;
                    let k = window_changepoint(&signal, width, jump)
                        .with_context(|| format!("line {n}"))?;
                    writeln!(out, "{}", k.unwrap_or(signal.len()))?;
                }
                Ok(())
            }
            SssCommand::Detect {
                input,
                range_m,
                csv,
            } => {
                let name = input.to_string_lossy().to_ascii_lowercase();
                if name.ends_with(".png") || name.ends_with(".xtf") {
                    return super::sss_real::detect(&input, csv);
                }
                let text = read(&input)?;
                if super::sss_real::is_waterfall_csv(&text) {
                    return super::sss_real::detect(&input, csv);
                }
                let mut det = SidescanDetector::default();
                let stdout = std::io::stdout();
                let mut out = stdout.lock();
                for (n, line) in numbered_lines(&text) {
                    let (side, rest) = line.split_once(',').unwrap_or((line, ""));
                    let side = match side.trim() {
                        "port" => Side::Port,
                        "starboard" => Side::Starboard,
                        other => bail!("line {n}: side must be port or starboard, found {other:?}"),
                    };
                    let samples: Vec<f32> = parse_numbers(rest, n)?
                        .into_iter()
                        .map(|v| v as f32)
                        .collect();
                    let ping = SonarPing {
                        side,
                        range_m,
                        samples,
                    };
                    let found = det.detect(&ping).with_context(|| format!("line {n}"))?;
                    for d in found.iter() {
                        let mut v = serde_json::to_value(d)?;
                        if let Some(o) = v.as_object_mut() {
                            o.insert("ping".into(), n.into());
                            o.insert("side".into(), serde_json::to_value(side)?);
                        }
                        writeln!(out, "{v}")?;
                    }
                }
                Ok(())
            }
            SssCommand::Waterfall { input, out } => super::sss_real::waterfall(&input, &out),
            SssCommand::Compare {
                input,
                python,
                json,
            } => {
                let python = match python {
                    Some(p) => p,
                    None => crate::peers::python()?,
                };
                super::sss_real::compare(&input, &python, json)
            }
            SssCommand::Bench { python, quick } => {
                let python = match python {
                    Some(p) => p,
                    None => crate::peers::python()?,
                };
                super::sss_bench::run(&python, quick)
            }
            SssCommand::Evaluate {
                scenario,
                seed,
                json,
                nav_offset_m,
                margin_m,
                survey_depth_m,
                survey_speed_mps,
            } => {
                let scen =
                    Scenario::load(&scenario).with_context(|| format!("scenario {scenario}"))?;
                let mut o = EvaluateOptions {
                    seed,
                    ..EvaluateOptions::default()
                };
                if let Some(v) = nav_offset_m {
                    o.nav_offset_m = v;
                }
                if let Some(v) = margin_m {
                    o.survey_margin_m = v;
                }
                if let Some(v) = survey_depth_m {
                    o.survey_depth_m = v;
                }
                if let Some(v) = survey_speed_mps {
                    o.survey_speed_mps = v;
                }
                let e = evaluate(&scen, &o)?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&e)?);
                } else {
                    print!("{}", render_text(&e));
                }
                Ok(())
            }
        }
    }
}

/// "north,east" as two finite numbers.
fn parse_pair(text: &str) -> Result<[f64; 2], String> {
    let mut it = text.split(',').map(|s| s.trim().parse::<f64>());
    match (it.next(), it.next(), it.next()) {
        (Some(Ok(a)), Some(Ok(b)), None) if a.is_finite() && b.is_finite() => Ok([a, b]),
        _ => Err(format!("expected \"north,east\" in metres, found {text:?}")),
    }
}

fn read(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

/// Non-blank lines with their 1-based numbers.
fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| (i + 1, l))
}

/// Comma-separated numbers of line `n`, naming the first that does not parse.
fn parse_numbers(line: &str, n: usize) -> anyhow::Result<Vec<f64>> {
    if line.trim().is_empty() {
        return Ok(Vec::new());
    }
    line.split(',')
        .enumerate()
        .map(|(i, s)| {
            s.trim()
                .parse::<f64>()
                .with_context(|| format!("line {n}, field {}: {s:?} is not a number", i + 1))
        })
        .collect()
}
