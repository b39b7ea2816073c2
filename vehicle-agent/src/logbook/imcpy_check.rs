//! Cross-check of the mission log with an independent IMC implementation: a synthetic run is logged
//! to `Data.lsf.gz` and `tests/neptus/lsf_check.py` parses it with imcpy (DUNE's C++ codec).
//! Fails, never skips, when the Python peers are missing.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::*;
use hardware::pose::PoseEstimate;
use protocol::{MissionState, PlanPoint};

fn python() -> PathBuf {
    crate::peers::python().unwrap_or_else(|e| panic!("{e:#}"))
}

/// A vehicle driving east at 1 m/s and 2 m depth for 60 s, pinging at 5 Hz, with a plan running.
fn synthetic_run(dir: &Path) -> LogCounts {
    let frame = LocalFrame::new(58.249721, 11.44624);
    let mut log = MissionLog::create(dir, LogConfig::new("sim-1", frame, 1.8e9)).unwrap();
    let mut status = MissionStatus {
        vehicle_id: "sim-1".into(),
        time_unix_s: 0.0,
        plan_id: Some("east".into()),
        revision: 1,
        hash: None,
        state: MissionState::Running,
        progress: 0.0,
        current: Some(PlanPoint::Waypoint {
            leg: 0,
            along_m: 0.0,
        }),
        paused_at: None,
    };
    for step in 0..=600 {
        let t = f64::from(step) * 0.1;
        let pose = PoseEstimate {
            t_s: t,
            east_m: t,
            depth_m: 2.0,
            heading_rad: std::f64::consts::FRAC_PI_2,
            u_mps: 1.0,
            altitude_m: Some(12.0),
            ..PoseEstimate::default()
        };
        log.log_pose(t, &pose).unwrap();
        status.progress = t / 60.0;
        if step == 600 {
            status.state = MissionState::Completed;
        }
        log.log_mission(t, &status).unwrap();
        if step % 2 == 0 {
            for side in [Side::Port, Side::Starboard] {
                let samples = (0..500).map(|i| ((i + step) % 50) as f32 / 50.0).collect();
                log.log_sonar(
                    t,
                    &SonarPing {
                        side,
                        range_m: 40.0,
                        samples,
                    },
                )
                .unwrap();
            }
        }
    }
    log.log_event(
        60.0,
        &VehicleEvent {
            vehicle_id: "sim-1".into(),
            time_unix_s: 0.0,
            severity: Severity::Info,
            category: "transition".into(),
            text: "plan completed".into(),
        },
    )
    .unwrap();
    let counts = log.counts();
    log.finish().unwrap();
    counts
}

#[test]
fn imcpy_parses_the_mission_log_and_finds_estimated_state_and_sidescan() {
    let dir = std::env::temp_dir().join(format!("kelpie-logbook-{}", std::process::id()));
    let counts = synthetic_run(&dir);
    assert_eq!(counts.sonar_pings, 301, "5 Hz for 60 s, both sides joined");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/neptus/lsf_check.py");
    let out = Command::new(python())
        .arg(&script)
        .arg(dir.join(LOG_FILE_NAME))
        .output()
        .expect("running the imcpy peer");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "imcpy could not parse the log: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("JSON from the peer");
    assert_eq!(report["first"], "LoggingControl", "{report}");
    let counts_seen = &report["counts"];
    assert_eq!(
        counts_seen["EstimatedState"], counts.estimated_states,
        "{report}"
    );
    assert_eq!(counts_seen["SonarData"], 301, "{report}");
    assert_eq!(
        counts_seen["PlanControlState"], counts.plan_states,
        "{report}"
    );
    assert_eq!(counts_seen["LogBookEntry"], 1, "{report}");
    let ping = &report["sonar"][0];
    assert_eq!(ping["type"], 0, "SIDESCAN");
    assert_eq!(ping["samples"], 1000, "500 samples a side, joined");
    assert_eq!(ping["max_range"], 40);
    let last = &report["positions"][5];
    let (lat, lon) = LocalFrame::new(58.249721, 11.44624).to_geo(0.0, 60.0);
    assert!(
        (last[0].as_f64().unwrap() - lat.to_radians()).abs() < 1e-9,
        "{report}"
    );
    assert!(
        (last[1].as_f64().unwrap() - lon.to_radians()).abs() < 1e-9,
        "{report}"
    );
    assert_eq!(last[2], 2.0);
}
