//! Cross-check: Kelpie's window change points against ruptures' `Window(model="l2")` (PyPI), the
//! same index on every ping, ties and plateaus included; once through the `sss changepoints` CLI.

mod support;

use autonomy::perception::synth::{sidescan_ping, to_csv};
use autonomy::perception::window_changepoint;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vehicle_agent::cli::sss_bench::{ruptures_peer, temp_dir};

/// Hand-made signals where exact arithmetic ties: constants, alternations, lone spikes, steps.
fn tie_signals() -> Vec<Vec<f64>> {
    let mut v = vec![
        vec![0.0; 50],
        vec![0.1; 64],
        vec![3.0; 33],
        (0..60).map(|i| (i % 2) as f64).collect(),
        (0..60).map(|i| ((i / 3) % 2) as f64 * 0.3).collect(),
        (0..80).map(|i| if i == 40 { 1.0 } else { 0.0 }).collect(),
        (0..80)
            .map(|i| if i == 20 || i == 60 { 1.0 } else { 0.0 })
            .collect(),
        (0..90).map(|i| if i >= 45 { 0.7 } else { 0.2 }).collect(),
        (0..90).map(|i| (i / 30) as f64).collect(),
        (0..100)
            .map(|i| {
                if (30..35).contains(&i) || (70..75).contains(&i) {
                    2.5
                } else {
                    0.5
                }
            })
            .collect(),
    ];
    v.push((0..5).map(|i| i as f64).collect());
    v
}

#[test]
fn changepoints_match_ruptures_on_every_ping() {
    let py = support::python();
    let dir = temp_dir("cp-peer").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5064);
    let groups: &[(usize, usize)] = &[
        (4, 1),
        (10, 1),
        (19, 1),
        (50, 1),
        (100, 1),
        (100, 5),
        (7, 2),
        (2, 1),
    ];
    let lengths = [40usize, 150, 400, 1000, 1200];
    let mut total = 0;
    let mut checked_cli = false;
    for &(width, jump) in groups {
        let mut pings: Vec<Vec<f64>> = (0..30)
            .map(|i| sidescan_ping(&mut rng, lengths[i % lengths.len()], (i % 4) as u32))
            .collect();
        pings.extend(tie_signals());
        // ruptures refuses signals shorter than its sanity check allows (an error on both sides).
        pings.retain(|p| p.len() >= 2usize.div_ceil(jump) * jump + 2);
        let csv = dir.join(format!("w{width}_j{jump}.csv"));
        std::fs::write(&csv, to_csv(&pings)).unwrap();
        let peer = ruptures_peer(&py, &csv, width, jump).unwrap();
        assert_eq!(peer.indices.len(), pings.len());
        for (i, (p, &want)) in pings.iter().zip(&peer.indices).enumerate() {
            let got = window_changepoint(p, width, jump)
                .unwrap()
                .unwrap_or(p.len());
            assert_eq!(
                got,
                want,
                "width {width} jump {jump} ping {i} (len {})",
                p.len()
            );
            total += 1;
        }
        if !checked_cli && width == 19 {
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_vehicle-agent"))
                .args([
                    "sss",
                    "changepoints",
                    "--width",
                    &width.to_string(),
                    "--jump",
                    &jump.to_string(),
                    "--input",
                ])
                .arg(&csv)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let cli: Vec<usize> = String::from_utf8(out.stdout)
                .unwrap()
                .lines()
                .map(|l| l.parse().unwrap())
                .collect();
            assert_eq!(cli, peer.indices, "CLI output differs from ruptures");
            checked_cli = true;
        }
    }
    assert!(checked_cli);
    assert!(total >= 200, "only {total} pings compared");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn cli_reports_malformed_lines_by_number() {
    let dir = temp_dir("cp-cli-bad").unwrap();
    let csv = dir.join("bad.csv");
    std::fs::write(&csv, "1,2,3,4,5,6\n1,2,nan_x,4\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vehicle-agent"))
        .args([
            "sss",
            "changepoints",
            "--width",
            "2",
            "--jump",
            "1",
            "--input",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 2"), "{err}");
    std::fs::write(&csv, "1,2,NaN,4,5\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vehicle-agent"))
        .args(["sss", "changepoints", "--width", "2", "--input"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a finite number"));
    std::fs::remove_dir_all(&dir).ok();
}
