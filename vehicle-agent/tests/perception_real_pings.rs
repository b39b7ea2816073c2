//! The on-board waterfall tracker on real sidescan (testdata/sidescan): the targets on SAM's
//! development pings, scored by the sidescan scorer peer against the hand-marked fixtures; and
//! the XTF wreck file read whole, the wreck's ground-truth point at a detected return's near
//! edge, and its waterfall drawn.

use std::path::{Path, PathBuf};
use vehicle_agent::cli::sss_bench::temp_dir;
use vehicle_agent::cli::sss_real::{load, run_tracker, score_tracker};

fn testdata(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../testdata/sidescan")
        .join(rel)
}

fn num(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} missing in {v}"))
}

/// Issue 15's targets on the vendored SAM waterfall: seabed in 95 % of pings, rope recall 80 %
/// with false ropes under 2 %, every labelled buoy found (author's labels and checked positions).
#[test]
fn sam_development_pings_meet_the_targets() {
    let python = vehicle_agent::peers::python().expect("the Python peers (KELPIE_PYTHON)");
    let dir = temp_dir("real-pings-sam").unwrap();
    let png = testdata("sam-algae-farm/pings-rows3000-7607.png");
    let s = score_tracker(&python, &png, &dir).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    for side in ["port", "stbd"] {
        let found = num(&s, &["seabed", side, "found_pct"]);
        assert!(
            found >= 95.0,
            "seabed {side}: {found} % of clear pings\n{s:#}"
        );
    }
    let recall = num(&s, &["rope", "both", "recall_pct"]);
    let false_ropes = num(&s, &["rope", "both", "false_rope_pct"]);
    assert!(recall >= 80.0, "rope recall {recall} %\n{s:#}");
    assert!(false_ropes < 2.0, "false ropes {false_ropes} %\n{s:#}");
    for labels in ["buoys_author", "buoys_checked"] {
        let n = num(&s, &[labels, "labels"]);
        let found = num(&s, &[labels, "found_by_region"]);
        assert_eq!(found, n, "{labels}: {found} of {n}\n{s:#}");
    }
}

/// The wreck file: 461 pings of 1024 samples a side, all read; at the ground-truth ping the
/// starboard seabed's first return is detected just beyond the ground-truth point (which marks
/// the near edge of the return, xtf/README.md); and its waterfall is drawn.
#[test]
fn the_xtf_wreck_is_read_whole_and_its_ground_truth_lies_at_a_detected_return() {
    let xtf = testdata("xtf/scotsman-iver2.xtf");
    let rec = load(&xtf).unwrap();
    assert_eq!(rec.pings.len(), 461);
    assert!(rec
        .pings
        .iter()
        .all(|p| p.port.len() == 1024 && p.starboard.len() == 1024));
    let hits = std::fs::read_to_string(testdata("xtf/scotsman-iver2.xtf.hits")).unwrap();
    let f: Vec<usize> = hits
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let (channel, sample, ping) = (f[0], f[1], f[2]);
    assert_eq!(channel, 1, "starboard");
    let found = run_tracker(&rec).unwrap();
    // The near edge: the detected return starts at or up to 20 samples beyond the point, on the
    // ground-truth ping and the pings round it.
    for f in &found[ping - 3..=ping + 3] {
        let p = f.row;
        let s = f.starboard.seabed.expect("a starboard return");
        assert!(
            (sample..=sample + 20).contains(&s),
            "ping {p}: return at {s}, ground truth at {sample}"
        );
    }
    let dir = temp_dir("real-pings-xtf").unwrap();
    let out = dir.join("wreck.png");
    let png = vehicle_agent::sss_waterfall::render(&rec, &found).unwrap();
    std::fs::write(&out, &png).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(std::fs::read(&out).unwrap()));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (2048, 461));
    std::fs::remove_dir_all(&dir).ok();
}
