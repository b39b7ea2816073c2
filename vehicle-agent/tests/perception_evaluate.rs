//! Perception on simulated passes over Kristineberg (the paper's site): rope detection precision
//! and recall on straight passes, and the buoy map after one circuit, over several seeds.

use hardware::Side;
use sim::Scenario;
use vehicle_agent::sss_evaluate::{evaluate, EvaluateOptions};

/// Floors and ceilings the pipeline must keep on every seed.
const MIN_PASS_RECALL: f64 = 0.95;
const MIN_PASS_PRECISION: f64 = 0.93;
const MIN_OVERALL_PRECISION: f64 = 0.95;
const MAX_BUOY_RMSE_M: f64 = 0.25;

#[test]
fn kristineberg_passes_find_the_ropes_and_the_circuit_maps_every_buoy() {
    let scenario = Scenario::load("kristineberg").unwrap();
    for seed in 1..=3 {
        let e = evaluate(
            &scenario,
            &EvaluateOptions {
                seed,
                ..EvaluateOptions::default()
            },
        )
        .unwrap();
        assert_eq!(e.passes.len(), 4, "two lines, both sides");
        for p in &e.passes {
            assert!(p.rope_in_view > 200, "seed {seed}: {p:?}");
            assert!(p.recall >= MIN_PASS_RECALL, "seed {seed}: {p:?}");
            assert!(p.precision >= MIN_PASS_PRECISION, "seed {seed}: {p:?}");
            assert!(p.rms_error_m.unwrap() < 0.2, "seed {seed}: {p:?}");
        }
        assert!(e.precision() >= MIN_OVERALL_PRECISION, "seed {seed}");
        let c = &e.circuit;
        assert_eq!(c.buoys_true, 6);
        assert_eq!(c.buoys_matched, 6, "seed {seed}: {c:?}");
        assert_eq!(c.spurious, 0, "seed {seed}: {c:?}");
        assert!(
            c.buoy_rmse_m.unwrap() <= MAX_BUOY_RMSE_M,
            "seed {seed}: {c:?}"
        );
        assert_eq!(c.lines_fitted, 2, "seed {seed}: {c:?}");
        assert!(c.line_offset_errors_m.iter().all(|&d| d < 1.0), "{c:?}");
    }
}

#[test]
fn a_navigation_offset_moves_the_map_but_not_the_scores() {
    // Scores are taken in the true frame with the offset removed: detection quality is unchanged.
    let scenario = Scenario::load("kristineberg").unwrap();
    let base = evaluate(&scenario, &EvaluateOptions::default()).unwrap();
    let shifted = evaluate(
        &scenario,
        &EvaluateOptions {
            nav_offset_m: [2.0, -1.0],
            ..EvaluateOptions::default()
        },
    )
    .unwrap();
    assert_eq!(shifted.circuit.buoys_matched, base.circuit.buoys_matched);
    let (a, b) = (&base.passes[0], &shifted.passes[0]);
    assert_eq!((a.line, a.side), (0, Side::Starboard));
    assert!((a.recall - b.recall).abs() < 0.02 && (a.precision - b.precision).abs() < 0.02);
}

#[test]
fn evaluation_is_repeatable_for_a_seed() {
    let scenario = Scenario::load("kristineberg").unwrap();
    let o = EvaluateOptions {
        seed: 5,
        ..EvaluateOptions::default()
    };
    assert_eq!(
        evaluate(&scenario, &o).unwrap(),
        evaluate(&scenario, &o).unwrap()
    );
}

#[test]
fn options_no_vehicle_could_fly_are_errors() {
    let scenario = Scenario::load("kristineberg").unwrap();
    for o in [
        EvaluateOptions {
            survey_depth_m: 30.0,
            ..EvaluateOptions::default()
        },
        EvaluateOptions {
            survey_speed_mps: 0.0,
            ..EvaluateOptions::default()
        },
        EvaluateOptions {
            survey_margin_m: -1.0,
            ..EvaluateOptions::default()
        },
        EvaluateOptions {
            nav_offset_m: [f64::NAN, 0.0],
            ..EvaluateOptions::default()
        },
    ] {
        assert!(evaluate(&scenario, &o).is_err(), "{o:?}");
    }
}
