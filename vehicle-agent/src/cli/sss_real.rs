//! `vehicle-agent sss detect|waterfall|compare` on real recordings (SAM's waterfall PNG/CSV, XTF):
//! the imperative shell that reads the file, runs the on-board tracker, writes the picture, and
//! runs the seed's per-ping detector and the scorer (Python peers) for the comparison table.
//!
//! Files and processes only here; the detector and the loaders never do IO.

use crate::sss_recording::{parse, Recording, RecordingKind};
use crate::sss_track::{detections_csv, track, PingFound};
use anyhow::{bail, Context};
use autonomy::perception::tracker::TrackerConfig;
use serde_json::Value;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Read and parse a recording file (its kind from its extension).
pub fn load(path: &Path) -> anyhow::Result<Recording> {
    let name = path.to_string_lossy();
    let kind = RecordingKind::from_name(&name)?;
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    parse(kind, &bytes).with_context(|| format!("{} ({kind})", path.display()))
}

/// Whether a CSV is SAM's waterfall rather than `side,samples...` lines.
pub fn is_waterfall_csv(text: &str) -> bool {
    text.lines()
        .find(|l| !l.trim().is_empty())
        .is_some_and(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
}

/// Run the tracker over a loaded recording.
pub fn run_tracker(rec: &Recording) -> anyhow::Result<Vec<PingFound>> {
    track(rec, TrackerConfig::default()).map_err(|(row, e)| anyhow::anyhow!("ping {row}: {e}"))
}

/// `sss detect` on a recording: one JSON line per detection, or the scorer's CSV.
pub fn detect(path: &Path, csv: bool) -> anyhow::Result<()> {
    let rec = load(path)?;
    let found = run_tracker(&rec)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if csv {
        out.write_all(detections_csv(&found).as_bytes())?;
        return Ok(());
    }
    for f in &found {
        for (side, s) in [("port", &f.port), ("starboard", &f.starboard)] {
            if let Some(k) = s.seabed {
                writeln!(
                    out,
                    r#"{{"ping":{},"side":"{side}","kind":"nadir","index":{k}}}"#,
                    f.row
                )?;
            }
            if let Some(k) = s.rope {
                writeln!(
                    out,
                    r#"{{"ping":{},"side":"{side}","kind":"rope","index":{k}}}"#,
                    f.row
                )?;
            }
            if let Some(b) = s.buoy {
                let v = serde_json::json!({
                    "ping": f.row, "side": side, "kind": "buoy", "index": b.index,
                    "near": b.near, "far": b.far, "contrast": b.contrast, "z": b.z,
                    "first_ping": rec.pings.get(b.first_ping as usize).map(|p| p.row),
                    "last_ping": rec.pings.get(b.last_ping as usize).map(|p| p.row),
                });
                writeln!(out, "{v}")?;
            }
        }
    }
    Ok(())
}

/// `sss waterfall`: the recording with its detections drawn over it, as a PNG.
pub fn waterfall(input: &Path, out: &Path) -> anyhow::Result<()> {
    let rec = load(input)?;
    let found = run_tracker(&rec)?;
    let png = crate::sss_waterfall::render(&rec, &found)?;
    std::fs::write(out, png).with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "{}: {} pings drawn to {}",
        input.display(),
        rec.pings.len(),
        out.display()
    );
    Ok(())
}

/// The peers' directory (`tests/peers` at the workspace root).
fn peers_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/peers")
}

fn python_out(python: &Path, args: &[&str]) -> anyhow::Result<Vec<u8>> {
    let out = Command::new(python)
        .args(args)
        .output()
        .with_context(|| format!("running {} {args:?}", python.display()))?;
    if !out.status.success() {
        bail!(
            "{args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(out.stdout)
}

/// Score a detections CSV with the scorer peer; its JSON.
pub fn score(python: &Path, detections: &Path) -> anyhow::Result<Value> {
    let script = peers_dir().join("score_sidescan_detections.py");
    let out = python_out(
        python,
        &[
            &script.to_string_lossy(),
            &detections.to_string_lossy(),
            "--json",
        ],
    )?;
    serde_json::from_slice(&out).context("the scorer printed unexpected output")
}

/// The project's detections on `input`, scored; and the CSV's path.
pub fn score_tracker(python: &Path, input: &Path, dir: &Path) -> anyhow::Result<Value> {
    let rec = load(input)?;
    let found = run_tracker(&rec)?;
    let csv = dir.join("kelpie-detections.csv");
    std::fs::write(&csv, detections_csv(&found))
        .with_context(|| format!("writing {}", csv.display()))?;
    score(python, &csv)
}

/// `sss compare`: the project's tracker and the seed's per-ping detector, scored side by side.
pub fn compare(input: &Path, python: &Path, json: bool) -> anyhow::Result<()> {
    let dir = super::sss_bench::temp_dir("sss-compare")?;
    let kelpie = score_tracker(python, input, &dir)?;
    let seed_csv = dir.join("seed-detections.csv");
    let script = peers_dir().join("seed_sidescan_detector.py");
    let out = python_out(
        python,
        &[
            &script.to_string_lossy(),
            "--input",
            &input.to_string_lossy(),
        ],
    )?;
    std::fs::write(&seed_csv, out)?;
    let seed = score(python, &seed_csv)?;
    std::fs::remove_dir_all(&dir).ok();
    if json {
        let v = serde_json::json!({"kelpie": kelpie, "seed": seed});
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", table(&kelpie, &seed));
    }
    Ok(())
}

/// A figure from the scorer's JSON as text.
fn fig(v: &Value, path: &[&str]) -> String {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    match x {
        Value::Null => "-".into(),
        Value::Number(n) => n.to_string(),
        other => other.to_string(),
    }
}

/// The side-by-side table (Markdown).
pub fn table(kelpie: &Value, seed: &Value) -> String {
    let mut s =
        String::from("| figure | Kelpie tracker | seed per-ping detector |\n|---|---|---|\n");
    let mut row = |name: String, path: &[&str], unit: &str| {
        let _ = writeln!(
            s,
            "| {name} | {}{unit} | {}{unit} |",
            fig(kelpie, path),
            fig(seed, path)
        );
    };
    for side in ["port", "stbd"] {
        row(
            format!("seabed within 10 samples, {side}, of pings with a clear first return"),
            &["seabed", side, "found_pct"],
            " %",
        );
        row(
            format!("seabed within 10 samples, {side}, of all pings"),
            &["seabed", side, "found_pct_of_all_pings"],
            " %",
        );
        row(
            format!("seabed ping-to-ping jitter, {side}, mean where clear"),
            &["seabed", side, "clear_jitter_mean"],
            " samples",
        );
        row(
            format!("seabed ping-to-ping jitter, {side}, mean over all pings"),
            &["seabed", side, "ping_to_ping_jitter_mean"],
            " samples",
        );
    }
    for side in ["port", "stbd", "both"] {
        row(
            format!("rope recall (within 5 samples) where visible, {side}"),
            &["rope", side, "recall_pct"],
            " %",
        );
        row(
            format!("false ropes where no rope is visible, {side}"),
            &["rope", side, "false_rope_pct"],
            " %",
        );
    }
    for (name, key) in [
        ("author's labels", "buoys_author"),
        ("checked positions", "buoys_checked"),
    ] {
        for (how, k) in [
            ("by start", "found_by_start"),
            ("by region", "found_by_region"),
        ] {
            let _ = writeln!(
                s,
                "| buoys matched, {name}, {how} (15 pings, 10 samples) | {} / {} | {} / {} |",
                fig(kelpie, &[key, k]),
                fig(kelpie, &[key, "labels"]),
                fig(seed, &[key, k]),
                fig(seed, &[key, "labels"]),
            );
        }
    }
    let _ = writeln!(
        s,
        "| buoy detections (near no label) | {} ({}) | {} ({}) |",
        fig(kelpie, &["buoys_author", "buoy_detections"]),
        fig(kelpie, &["buoys_author", "buoy_detections_near_no_label"]),
        fig(seed, &["buoys_author", "buoy_detections"]),
        fig(seed, &["buoys_author", "buoy_detections_near_no_label"]),
    );
    s
}
