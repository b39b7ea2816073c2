//! The mission log of a simulated mission is an LSF log that imcpy (DUNE's own codec) parses, with
//! EstimatedState and SonarData in it: what Neptus MRA needs to replay the run and its sidescan.

mod support;

use std::path::Path;
use std::process::Command;

use sim::Scenario;
use vehicle_agent::harness::run::{run_mission, RunOptions};

#[test]
fn imcpy_parses_the_mission_log_of_a_simulated_inspection() {
    let mut scenario = Scenario::load("kristineberg").expect("built-in scenario");
    // The first four minutes: surface fix, the leg to the farm fix, that fix, and the start of
    // the circle, sidescan on.
    scenario.duration_limit_s = 240.0;
    let dir = std::env::temp_dir().join(format!("kelpie-simulate-lsf-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let options = RunOptions {
        mission_log: Some(dir.clone()),
        ..RunOptions::default()
    };
    let report = run_mission(&scenario, 1, options);
    assert!(report.sim_time_s > 200.0, "ran {} s", report.sim_time_s);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/neptus/lsf_check.py");
    let out = Command::new(support::python())
        .arg(&script)
        .arg(dir.join("Data.lsf.gz"))
        .output()
        .expect("running the imcpy check");
    assert!(
        out.status.success(),
        "imcpy could not parse the log: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("JSON from lsf_check.py");
    assert_eq!(report["first"], "LoggingControl", "{report}");
    let counts = &report["counts"];
    assert!(
        counts["EstimatedState"].as_u64().unwrap_or(0) > 100,
        "{report}"
    );
    assert!(counts["SonarData"].as_u64().unwrap_or(0) > 50, "{report}");
    assert!(
        counts["PlanControlState"].as_u64().unwrap_or(0) > 0,
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
