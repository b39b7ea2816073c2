//! The `sss detect` command on a recorded-style CSV: one JSON line per detection, malformed
//! lines named by number.

use autonomy::perception::synth::sidescan_ping;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vehicle_agent::cli::sss_bench::temp_dir;

fn run(args: &[&str], file: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_vehicle-agent"))
        .args(args)
        .arg(file)
        .output()
        .unwrap()
}

#[test]
fn detect_prints_nadir_and_rope_per_ping_as_json_lines() {
    let dir = temp_dir("detect-cli").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut text = String::new();
    for i in 0..6 {
        let p = sidescan_ping(&mut rng, 1000, 0);
        let side = if i % 2 == 0 { "port" } else { "starboard" };
        let fields: Vec<String> = p.iter().map(|v| format!("{v}")).collect();
        text.push_str(&format!("{side},{}\n", fields.join(",")));
    }
    let csv = dir.join("pings.csv");
    std::fs::write(&csv, text).unwrap();
    let out = run(&["sss", "detect", "--input"], &csv);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let nadirs = lines.iter().filter(|v| v["kind"] == "nadir").count();
    let ropes = lines.iter().filter(|v| v["kind"] == "rope").count();
    assert_eq!(nadirs, 6, "{lines:?}");
    assert!(ropes >= 5, "only {ropes} ropes in 6 pings with a rope each");
    assert!(lines
        .iter()
        .all(|v| v["slant_range_m"].as_f64().is_some() && v["confidence"].as_f64().is_some()));
    assert_eq!(lines[0]["side"], "port");

    std::fs::write(&csv, "port,0.1,0.2\nsideways,0.1,0.2\n").unwrap();
    let out = run(&["sss", "detect", "--input"], &csv);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 2"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn evaluate_prints_pass_and_circuit_scores_as_json() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vehicle-agent"))
        .args([
            "sss",
            "evaluate",
            "--scenario",
            "kristineberg",
            "--seed",
            "2",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["passes"].as_array().unwrap().len(), 4);
    assert_eq!(v["circuit"]["buoys_true"], 6);
    assert!(v["circuit"]["buoy_rmse_m"].as_f64().is_some());
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_vehicle-agent"))
        .args(["sss", "evaluate", "--scenario", "atlantis"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("atlantis"));
}
