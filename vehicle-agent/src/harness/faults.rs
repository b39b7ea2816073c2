//! The fault matrix: every fault the vehicle must survive, each run over several seeds, with the
//! behaviour expected of it and the figure it is judged on (`vehicle-agent faults`). It builds
//! scenarios and judges reports; the runs themselves are `run_mission`.

use hardware::SensorKind;
use protocol::CommandKind;
use sim::{FaultKind, FaultSpec, Scenario};

use super::report::{Outcome, Report};
use super::run::{
    default_config, run_mission, waypoint_plan, RunOptions, ScriptAction, ScriptItem,
};

/// When a sensor or vehicle fault strikes in the square's runs, s: at 2 m, under way on its
/// first leg (it dives after its 20 s GPS wait).
pub const FAULT_AT_S: f64 = 60.0;
/// The tree's period: a breach is acted on within one tick, s.
const TICK_S: f64 = 0.1;
/// An emergency must have the vehicle at the surface this soon, s.
pub const SURFACE_WITHIN_S: f64 = 30.0;

/// One case of the matrix.
pub struct Case {
    pub name: &'static str,
    /// What goes wrong.
    pub fault: &'static str,
    /// What the vehicle must do, and report.
    pub expected: &'static str,
    /// The figure each seed is judged on, with its bound.
    pub figure: &'static str,
    setup: fn() -> (Scenario, RunOptions),
    judge: fn(&Report) -> Verdict,
}

/// One seed's judgement.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub pass: bool,
    /// The measured figure.
    pub value: f64,
    /// Why it failed, when it did.
    pub why: String,
}

impl Verdict {
    fn new(value: f64, failures: Vec<String>) -> Self {
        Self {
            pass: failures.is_empty(),
            value,
            why: failures.join("; "),
        }
    }
}

/// A case over its seeds.
pub struct CaseResult {
    pub name: &'static str,
    pub fault: &'static str,
    pub expected: &'static str,
    pub figure: &'static str,
    pub seeds: Vec<(u64, Verdict)>,
}

impl CaseResult {
    /// Every seed passed.
    pub fn passed(&self) -> bool {
        self.seeds.iter().all(|(_, v)| v.pass)
    }
}

fn kristineberg() -> Scenario {
    // A built-in always parses (checked by sim's tests).
    Scenario::builtin("kristineberg").unwrap_or_default()
}

fn fault(kind: FaultKind, at_s: f64, duration_s: f64) -> FaultSpec {
    FaultSpec {
        at_s,
        kind,
        duration_s,
        ..FaultSpec::default()
    }
}

/// A short square south of the Kristineberg farm at `depth_m` (start is at (100, 250)).
fn square(s: &Scenario, depth_m: f64, sidescan: bool) -> protocol::MissionPlan {
    let mut plan = waypoint_plan(
        s,
        "square",
        &[
            (90.0, 250.0, depth_m),
            (90.0, 280.0, depth_m),
            (70.0, 280.0, depth_m),
            (70.0, 250.0, depth_m),
        ],
    );
    if sidescan {
        if let protocol::PlanBody::Waypoints(w) = &mut plan.body {
            for p in w {
                p.sensors = vec!["sidescan".into()];
            }
        }
    }
    plan
}

fn square_with(faults: Vec<FaultSpec>, sidescan: bool) -> (Scenario, RunOptions) {
    let mut s = kristineberg();
    s.faults = faults;
    let plan = square(&s, 2.0, sidescan);
    (
        s,
        RunOptions {
            plan: Some(plan),
            ..RunOptions::default()
        },
    )
}

fn inspection_with(edit: fn(&mut Scenario)) -> (Scenario, RunOptions) {
    let mut s = kristineberg();
    edit(&mut s);
    (s, RunOptions::default())
}

/// An emergency naming `reason`, raised within `max_delay_s` of `at_s`, with the vehicle at the
/// surface within [`SURFACE_WITHIN_S`]; the figure is the delay.
fn emergency_judge(r: &Report, reason: &str, at_s: f64, max_delay_s: f64) -> Verdict {
    emergency_judge_within(r, reason, at_s, max_delay_s, SURFACE_WITHIN_S)
}

/// As [`emergency_judge`], the vehicle at the surface within `surface_within_s`, and surfacing
/// commanded on the tick that raised it.
fn emergency_judge_within(
    r: &Report,
    reason: &str,
    at_s: f64,
    max_delay_s: f64,
    surface_within_s: f64,
) -> Verdict {
    let mut failures = Vec::new();
    let Some(e) = r.emergencies.iter().find(|e| e.reason.contains(reason)) else {
        let seen: Vec<&str> = r.emergencies.iter().map(|e| e.reason.as_str()).collect();
        return Verdict::new(
            f64::NAN,
            vec![format!("no emergency naming {reason:?} (saw {seen:?})")],
        );
    };
    if r.emergencies[0].reason != e.reason {
        failures.push(format!("first emergency was {:?}", r.emergencies[0].reason));
    }
    let delay = e.t_s - at_s;
    if !(0.0..=max_delay_s).contains(&delay) {
        failures.push(format!("raised {delay:.1} s after the fault"));
    }
    if e.first_surface_command_t_s
        .is_none_or(|c| c - e.t_s > TICK_S + 1e-9)
    {
        failures.push("surfacing not commanded at once".into());
    }
    match e.surfaced_t_s {
        Some(up) if up - e.t_s <= surface_within_s => {}
        Some(up) => failures.push(format!("surfaced {:.0} s later", up - e.t_s)),
        None => failures.push("never surfaced".into()),
    }
    let reported = r
        .events
        .iter()
        .any(|ev| ev.category == "emergency" && ev.text.contains(reason));
    if !reported {
        failures.push("no emergency event".into());
    }
    Verdict::new(delay, failures)
}

/// The inspection completed, every line inspected and the vehicle at the surface at the end.
fn completed_failures(r: &Report, min_lines: usize) -> Vec<String> {
    let mut failures = Vec::new();
    if r.outcome != Outcome::Completed {
        failures.push(format!("outcome {:?}", r.outcome));
    }
    if r.lines_inspected < min_lines {
        failures.push(format!(
            "{} of {} lines inspected",
            r.lines_inspected, r.lines_total
        ));
    }
    if !r.surfaced {
        failures.push("not at the surface at the end".into());
    }
    if !r.emergencies.is_empty() {
        failures.push(format!("emergency {:?}", r.emergencies[0].reason));
    }
    failures
}

macro_rules! sensor_case {
    ($name:expr, $fault:expr, $kind:expr, $duration:expr, $reason:expr, $max:expr, $expected:expr, $figure:expr, $sidescan:expr) => {
        Case {
            name: $name,
            fault: $fault,
            expected: $expected,
            figure: $figure,
            setup: || square_with(vec![fault($kind, FAULT_AT_S, $duration)], $sidescan),
            judge: |r| emergency_judge(r, $reason, FAULT_AT_S, $max),
        }
    };
}

/// Battery charge at the start of the reserve case: about a minute of the square above the
/// 15 % reserve (0.12 % of 500 Wh at some 40 W under way).
const LOW_BATTERY_FRACTION: f64 = 0.1512;
/// The depth limit of the depth case, m, and the plan's depth beyond it.
const DEPTH_LIMIT_M: f64 = 3.0;
const TOO_DEEP_M: f64 = 4.0;
/// How far past its limit the vehicle may sink before it is back above it, m (the depth loop's
/// overshoot at 1 m/s).
const DEPTH_OVERSHOOT_M: f64 = 1.5;
/// A held vehicle must be at the surface this soon after its emergency, s (buoyancy only).
const ENTANGLED_SURFACE_WITHIN_S: f64 = 90.0;
/// When the link goes in the link case, s, and when the operator's pause is sent meanwhile.
const LINK_LOST_AT_S: f64 = 30.0;
const PAUSE_SENT_AT_S: f64 = 90.0;
/// The prior's displacement in the displaced-farm case, m (north, east): 20 m.
const DISPLACED_N_M: f64 = 12.0;
const DISPLACED_E_M: f64 = 16.0;
/// The buoys of a farm displaced 20 m must still be mapped to within this, m (standalone GPS:
/// the map carries the navigation's few metres).
const DISPLACED_BUOY_RMSE_M: f64 = 6.0;
/// A cross current at the plan's speed (the inspection's 1 m/s), m/s, east: across the lines.
const CROSS_CURRENT_MPS: f64 = 1.0;
/// How long the vehicle waits at the surface without GPS before the no-GPS case ends, s.
const NO_GPS_RUN_S: f64 = 200.0;

/// Every case of the matrix.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "leak",
            fault: "water ingress at 60 s",
            expected: "emergency surfacing, event naming the leak",
            figure: "s from fault to emergency (<= 1.1: 1 Hz sensor)",
            setup: || square_with(vec![fault(FaultKind::Leak, FAULT_AT_S, 0.0)], false),
            judge: |r| emergency_judge(r, "leak", FAULT_AT_S, 1.0 + TICK_S),
        },
        sensor_case!(
            "dvl_dropout",
            "DVL silent from 60 s for 30 s",
            FaultKind::Dropout(SensorKind::Dvl),
            30.0,
            "dvl data lost",
            2.0 + TICK_S,
            "emergency surfacing, event 'dvl data lost'",
            "s from fault to emergency (<= 2.1: watchdog 2 s)",
            false
        ),
        sensor_case!(
            "compass_failure",
            "compass silent from 60 s for 30 s",
            FaultKind::Dropout(SensorKind::Compass),
            30.0,
            "compass data lost",
            1.0 + TICK_S,
            "emergency surfacing, event 'compass data lost'",
            "s from fault to emergency (<= 1.1: watchdog 1 s)",
            false
        ),
        sensor_case!(
            "sonar_dropout",
            "sidescan silent from 60 s for 30 s",
            FaultKind::Dropout(SensorKind::Sonar),
            30.0,
            "sonar data lost",
            1.0 + TICK_S,
            "emergency surfacing, event 'sonar data lost'",
            "s from fault to emergency (<= 1.1: watchdog 1 s)",
            true
        ),
        sensor_case!(
            "compass_stuck",
            "compass repeats its last reading from 60 s",
            FaultKind::Stuck(SensorKind::Compass),
            0.0,
            "compass reading stuck",
            autonomy::brain::config::STUCK_WINDOW_S + 0.5,
            "emergency surfacing, event 'compass reading stuck'",
            "s from fault to emergency (<= 5.5: liveness window 5 s)",
            false
        ),
        sensor_case!(
            "dvl_stuck",
            "DVL repeats its last reading from 60 s",
            FaultKind::Stuck(SensorKind::Dvl),
            0.0,
            "dvl reading stuck",
            autonomy::brain::config::STUCK_WINDOW_S + 0.5,
            "emergency surfacing, event 'dvl reading stuck'",
            "s from fault to emergency (<= 5.5: liveness window 5 s)",
            false
        ),
        sensor_case!(
            "depth_stuck",
            "depth sensor repeats its last reading from 60 s",
            FaultKind::Stuck(SensorKind::Depth),
            0.0,
            "depth reading stuck",
            autonomy::brain::config::STUCK_WINDOW_S + 0.5,
            "emergency surfacing, event 'depth reading stuck'",
            "s from fault to emergency (<= 5.5: liveness window 5 s)",
            false
        ),
        Case {
            name: "gps_lost_at_surface",
            fault: "GPS gone from 30 s (after the home fix), never back",
            expected: "farm fix waited out, event 'no GPS fix', inspection completed by dead reckoning",
            figure: "lines inspected / lines (1: the passes follow the ropes it sees, whatever the dead reckoning's drift)",
            setup: || inspection_with(|s| s.faults = vec![fault(FaultKind::Dropout(SensorKind::Gps), 30.0, 0.0)]),
            judge: |r| {
                let mut failures = completed_failures(r, r.lines_total);
                if !r.events.iter().any(|e| e.category == "fault" && e.text.contains("no GPS fix")) {
                    failures.push("no 'no GPS fix' event".into());
                }
                Verdict::new(r.lines_inspected as f64 / r.lines_total.max(1) as f64, failures)
            },
        },
        Case {
            name: "gps_absent",
            fault: "no GPS at all, from the start",
            expected: "never dives without a first fix; waits at the surface, event 'no GPS fix'",
            figure: "deepest true depth, m (<= 0.5)",
            setup: || {
                let (mut s, o) = inspection_with(|s| s.faults = vec![fault(FaultKind::Dropout(SensorKind::Gps), 0.0, 0.0)]);
                s.duration_limit_s = NO_GPS_RUN_S;
                (s, o)
            },
            judge: |r| {
                let mut failures = Vec::new();
                if r.max_depth_m > 0.5 {
                    failures.push(format!("dived to {:.1} m", r.max_depth_m));
                }
                if !r.events.iter().any(|e| e.category == "fault" && e.text.contains("no GPS fix")) {
                    failures.push("no 'no GPS fix' event".into());
                }
                Verdict::new(r.max_depth_m, failures)
            },
        },
        Case {
            name: "depth_limit",
            fault: "plan at 4 m, limit 3 m",
            expected: "emergency surfacing, event naming the depth",
            figure: "deepest true depth past the limit, m (<= 1.5)",
            setup: || {
                let s = kristineberg();
                let mut cfg = default_config(&s);
                cfg.safety.max_depth_m = DEPTH_LIMIT_M;
                let plan = square(&s, TOO_DEEP_M, false);
                (s, RunOptions { plan: Some(plan), config: Some(cfg), ..RunOptions::default() })
            },
            judge: |r| {
                let e = emergency_judge(r, "depth", 0.0, f64::INFINITY);
                let over = r.max_depth_m - DEPTH_LIMIT_M;
                let mut failures: Vec<String> = (!e.pass).then(|| e.why.clone()).into_iter().collect();
                if over > DEPTH_OVERSHOOT_M {
                    failures.push(format!("{over:.2} m past the limit"));
                }
                Verdict::new(over, failures)
            },
        },
        Case {
            name: "battery_reserve",
            fault: "battery starts at 15.12 %, reserve 15 %",
            expected: "emergency surfacing when the reserve is reached, event naming the battery",
            figure: "s from emergency to the surface (<= 30)",
            setup: || {
                let (mut s, o) = square_with(vec![], false);
                s.vehicle.battery_fraction = LOW_BATTERY_FRACTION;
                (s, o)
            },
            judge: |r| {
                let e = emergency_judge(r, "battery", 0.0, f64::INFINITY);
                let up = r.emergencies.first().and_then(|e| Some(e.surfaced_t_s? - e.t_s)).unwrap_or(f64::NAN);
                Verdict { value: up, ..e }
            },
        },
        Case {
            name: "entangled",
            fault: "held in place from 60 s",
            expected: "emergency surfacing (floating up where it is held), event 'entangled'",
            figure: "s from fault to emergency (<= 35: 30 s without progress)",
            setup: || square_with(vec![fault(FaultKind::Entangled, FAULT_AT_S, 0.0)], false),
            // Held, it rises on its buoyancy alone: slower than under way.
            judge: |r| emergency_judge_within(r, "entangled", FAULT_AT_S, 35.0, ENTANGLED_SURFACE_WITHIN_S),
        },
        Case {
            name: "link_lost",
            fault: "no link to shore from 30 s, for good; the operator's pause at 90 s never arrives",
            expected: "carries on with its plan, completes it, surfaces and waits at the end",
            figure: "s flown without a link",
            setup: || {
                let (s, mut o) = square_with(vec![fault(FaultKind::CommsLoss, LINK_LOST_AT_S, 0.0)], false);
                o.script = vec![ScriptItem { at_s: PAUSE_SENT_AT_S, action: ScriptAction::Command(CommandKind::Pause) }];
                (s, o)
            },
            judge: |r| {
                let mut failures = completed_failures(r, 0);
                if r.operator.iter().any(|o| o.what == "pause") {
                    failures.push("the pause reached the vehicle without a link".into());
                }
                if r.link_down_s <= 0.0 {
                    failures.push("the link never went".into());
                }
                Verdict::new(r.link_down_s, failures)
            },
        },
        Case {
            name: "farm_displaced",
            fault: "the farm is 20 m from the operator's prior",
            expected: "finds the farm on its circuit, inspects every line, maps the buoys where they are",
            figure: "buoy error against the truth, m: the map's offset plus its shape RMSE (<= 6)",
            setup: || inspection_with(|s| {
                s.prior.offset_n_m = DISPLACED_N_M;
                s.prior.offset_e_m = DISPLACED_E_M;
            }),
            // Judged on the map laid on the truth: every buoy matched by its shape, and the shift
            // that lays it there (the navigation's error, a few metres with standalone GPS) plus
            // the residual within the bound. A map left at the prior would be 20 m off. (The
            // plain score matches within 3 m only, less than the GPS error it must allow for.)
            judge: |r| {
                let mut failures = completed_failures(r, r.lines_total);
                if r.buoys_mapped_aligned < r.buoys_total {
                    failures.push(format!("{} of {} buoys mapped", r.buoys_mapped_aligned, r.buoys_total));
                }
                let error = r.map_offset_m.unwrap_or(f64::NAN) + r.buoy_rmse_aligned_m.unwrap_or(f64::NAN);
                if error.is_nan() || error > DISPLACED_BUOY_RMSE_M {
                    failures.push(format!("buoys {error:.1} m off"));
                }
                Verdict::new(error, failures)
            },
        },
        Case {
            name: "buoy_missing",
            fault: "the middle buoy of line 0 is gone",
            expected: "inspects every line; the map holds no buoy where none is",
            figure: "buoys mapped / buoys in the water",
            setup: || inspection_with(|s| s.faults = vec![FaultSpec { kind: FaultKind::BuoyMissing, buoy: 1, ..FaultSpec::default() }]),
            judge: |r| {
                let mut failures = completed_failures(r, r.lines_total);
                if r.map_buoys > r.buoys_total {
                    failures.push(format!("{} buoys mapped, {} in the water", r.map_buoys, r.buoys_total));
                }
                Verdict::new(r.map_buoys as f64 / r.buoys_total.max(1) as f64, failures)
            },
        },
        Case {
            name: "rope_broken",
            fault: "line 0's rope parted at its middle (a gap)",
            expected: "carries on past the gap, inspects every line, completes",
            figure: "lines inspected / lines",
            setup: || inspection_with(|s| s.faults = vec![FaultSpec { kind: FaultKind::RopeBroken, line: 0, at_fraction: 0.5, ..FaultSpec::default() }]),
            judge: |r| {
                // The parted half sinks out of the sidescan's band: line 0 may be partly seen.
                let failures = completed_failures(r, r.lines_total.saturating_sub(1));
                Verdict::new(r.lines_inspected as f64 / r.lines_total.max(1) as f64, failures)
            },
        },
        Case {
            name: "cross_current",
            fault: "1 m/s current across the lines (the plan's speed)",
            expected: "flies its plan crabbing, no false entanglement, surfaces at the end; reports the crab angle (the lines' coverage in doubt)",
            figure: "largest true crab angle with the sidescan on, deg (> 30: the case is what it says)",
            setup: || inspection_with(|s| s.environment.current_e_mps = CROSS_CURRENT_MPS),
            judge: |r| {
                let mut failures = Vec::new();
                if r.emergencies.iter().any(|e| e.reason.contains("entangled")) {
                    failures.push("a current taken for entanglement".into());
                }
                if !r.surfaced {
                    failures.push("not at the surface at the end".into());
                }
                if !r.events.iter().any(|e| e.category == "fault" && e.text.contains("crabbing")) {
                    failures.push("no crab reported".into());
                }
                if r.max_crab_deg <= 30.0 {
                    failures.push(format!("crabbed only {:.0} deg", r.max_crab_deg));
                }
                Verdict::new(r.max_crab_deg, failures)
            },
        },
    ]
}

/// Run `case` over `seeds`, two at a time.
pub fn run_case(case: &Case, seeds: &[u64]) -> CaseResult {
    let mut results = Vec::with_capacity(seeds.len());
    for pair in seeds.chunks(2) {
        let verdicts: Vec<(u64, Verdict)> = std::thread::scope(|scope| {
            let handles: Vec<_> = pair
                .iter()
                .map(|&seed| {
                    scope.spawn(move || {
                        let (scenario, options) = (case.setup)();
                        let report = run_mission(&scenario, seed, options);
                        (seed, (case.judge)(&report))
                    })
                })
                .collect();
            handles
                .into_iter()
                .zip(pair)
                .map(|(h, &seed)| {
                    h.join().unwrap_or_else(|_| {
                        (
                            seed,
                            Verdict::new(f64::NAN, vec!["the run panicked".into()]),
                        )
                    })
                })
                .collect()
        });
        results.extend(verdicts);
    }
    CaseResult {
        name: case.name,
        fault: case.fault,
        expected: case.expected,
        figure: case.figure,
        seeds: results,
    }
}

/// The matrix as a Markdown table: case, fault, expected behaviour, figure, each seed's value,
/// and the verdict (with the first failure's reason).
pub fn table(results: &[CaseResult]) -> String {
    let mut out = String::from(
        "| case | fault | expected | figure | per seed | result |\n|---|---|---|---|---|---|\n",
    );
    for r in results {
        let values: Vec<String> = r
            .seeds
            .iter()
            .map(|(seed, v)| format!("{seed}: {:.2}", v.value))
            .collect();
        let passed = r.seeds.iter().filter(|(_, v)| v.pass).count();
        let verdict = match r.seeds.iter().find(|(_, v)| !v.pass) {
            None => format!("pass {passed}/{}", r.seeds.len()),
            Some((seed, v)) => format!("FAIL {passed}/{} (seed {seed}: {})", r.seeds.len(), v.why),
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            r.name,
            r.fault,
            r.expected,
            r.figure,
            values.join(", "),
            verdict
        ));
    }
    out
}
