//! Cross-check with the original system's own detector: ruptures' `Window(model="l2")` (as in
//! SAM's cpd_detector.py) run on the simulator's pings must find the nadir at the altitude and the
//! rope at its slant range.
//!
//! Needs the Python peers: `KELPIE_PYTHON` (or `<workspace>/.venv/bin/python3`) with ruptures and
//! numpy. Run: `KELPIE_PYTHON=/work/venv/bin/python cargo test -p vehicle-agent --test sim_ruptures`.

mod support;

use std::io::Write;
use std::process::{Command, Stdio};

use hardware::{ActuatorCommand, Hardware, SensorReading, Side};
use sim::{Scenario, SimWorld};

/// SAM's detector: nadir on ping[100:] with width 100; rope on ping[40:nadir] with width 4.
const PEER: &str = r#"
import json, sys
import numpy as np
import ruptures as rpt
out = []
for ping in json.load(sys.stdin):
    s = np.asarray(ping, dtype=float)
    nadir = rpt.Window(width=100, model="l2", jump=1).fit(s[100:]).predict(n_bkps=1)[0] + 100
    rope = rpt.Window(width=4, model="l2", jump=1).fit(s[40:nadir]).predict(n_bkps=1)[0] + 40
    out.append([int(nadir), int(rope)])
print(json.dumps(out))
"#;

/// (ping samples, expected nadir index, expected rope index) with the vehicle left of line 0.
fn pings() -> Vec<(Vec<f32>, usize, usize)> {
    let mut cases = Vec::new();
    for seed in [1u64, 2, 3] {
        for (offset, depth, along) in [(-5.0, 1.5, 7.0), (-4.0, 2.5, 20.0)] {
            let mut s = Scenario::builtin("kristineberg").unwrap();
            let probe = SimWorld::new(&s, seed);
            let rope = &probe.truth().ropes()[0];
            let h = probe.truth().farm.heading_rad;
            let (n, e) = rope.point_at(along);
            s.vehicle.start_n_m = n - offset * h.sin();
            s.vehicle.start_e_m = e + offset * h.cos();
            s.vehicle.start_depth_m = depth;
            s.vehicle.start_heading_deg = h.to_degrees();
            let mut w = SimWorld::new(&s, seed);
            w.actuate(&ActuatorCommand {
                rpm: 400.0,
                sonar_on: true,
                ..ActuatorCommand::IDLE
            });
            let mut out = Vec::new();
            let ping = loop {
                w.step(0.01);
                w.poll(&mut out);
                if let Some(p) = out.iter().find_map(|r| match &r.reading {
                    SensorReading::Sonar(p) if p.side == Side::Starboard => Some(p.clone()),
                    _ => None,
                }) {
                    break p;
                }
            };
            let t = w.truth();
            let res = ping.resolution_m();
            let (_, lateral) = t.rope_offset(0, t.pose.north_m, t.pose.east_m).unwrap();
            let rope_depth = t.ropes()[0]
                .points
                .iter()
                .min_by(|a, b| {
                    let d = |p: &&sim::farm::RopePoint| {
                        (p.north_m - t.pose.north_m).hypot(p.east_m - t.pose.east_m)
                    };
                    d(a).total_cmp(&d(b))
                })
                .unwrap()
                .depth_m;
            let rope_index = (lateral.hypot(rope_depth - t.pose.depth_m) / res) as usize;
            let nadir_index = (t.altitude_m() / res) as usize;
            cases.push((ping.samples, nadir_index, rope_index));
        }
    }
    cases
}

#[test]
fn ruptures_finds_the_nadir_and_the_rope_in_simulated_pings() {
    let cases = pings();
    let input: Vec<&Vec<f32>> = cases.iter().map(|c| &c.0).collect();
    let mut child = Command::new(support::python())
        .args(["-c", PEER])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the Python peer");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(serde_json::to_string(&input).unwrap().as_bytes())
        .unwrap();
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "peer failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let found: Vec<(usize, usize)> = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(found.len(), cases.len());
    for ((_, nadir, rope), (got_nadir, got_rope)) in cases.iter().zip(&found) {
        assert!(
            got_nadir.abs_diff(*nadir) <= 8,
            "nadir {got_nadir} expected {nadir}"
        );
        assert!(
            got_rope.abs_diff(*rope) <= 3,
            "rope {got_rope} expected {rope}"
        );
    }
}
