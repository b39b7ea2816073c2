//! How long a fleet inspection of one farm takes with 1, 2, 3, ... vehicles: the gateway's
//! allocator shares the farm's lines among N simulated vehicles started as `gateway --sim N`
//! starts them, then each vehicle's share is flown by the full on-board stack in the simulator
//! (in vehicle time, deterministic: vehicle k has seed k). The makespan is when the last
//! vehicle ends its lines (its hold-back included), not counting the way home. The vehicles'
//! farm maps are then fused as the gateway fuses a visit's, and the fused map and each vehicle's
//! own are scored against the simulator's buoys.
//!
//! `cargo run --release -p gateway --example fleet_makespan -- [SCENARIO] [N...]`
//! (default: commercial 1 2 3 6).

use gateway::farm::{allocate, fuse, FleetVehicle, LineModel};
use gateway::fleet_inspection::offer::ready_s;
use gateway::fleet_inspection::{farm_frame, farm_lines};
use gateway::simulated::scenario_for;
use protocol::{BuoyEstimate, FarmMap, InspectionPlan, PlanBody};
use vehicle_agent::harness::{
    inspection_plan, run_mission, score_buoy_estimates, RunOptions, BUOY_MATCH_M,
    INSPECTED_FRACTION,
};
use vehicle_agent::simulated::Scenario;

/// One vehicle's flight of its share.
struct Flown {
    vehicle_id: String,
    lines: Vec<usize>,
    /// Hold-back plus the time its lines ended, s of vehicle time.
    lines_done_s: f64,
    inspected: usize,
    completed: bool,
    /// Its farm map at the end, and how many true buoys it holds within [`BUOY_MATCH_M`].
    farm_map: Option<FarmMap>,
    matched: usize,
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "commercial".into());
    let mut fleets: Vec<usize> = args.map(|a| a.parse()).collect::<Result<_, _>>()?;
    if fleets.is_empty() {
        fleets = vec![1, 2, 3, 6];
    }
    let base = Scenario::load(&name).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let PlanBody::Inspection(plan) = inspection_plan(&base).body else {
        anyhow::bail!("the scenario's plan is not an inspection");
    };
    let lines = farm_lines(&plan);
    println!("| vehicles | makespan, s of vehicle time | x one vehicle's | 1/N | lines per vehicle | lines inspected | fused buoys, within {BUOY_MATCH_M} m of a true one | best vehicle's own |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut single = None;
    for n in fleets {
        let flown = fly(&base, &plan, n)?;
        let makespan = flown.iter().map(|f| f.lines_done_s).fold(0.0, f64::max);
        let single_s = *single.get_or_insert(makespan);
        let shares: Vec<String> = flown
            .iter()
            .map(|f| format!("{} {:?}", f.vehicle_id, f.lines))
            .collect();
        let inspected: usize = flown.iter().map(|f| f.inspected).sum();
        let all_completed = flown.iter().all(|f| f.completed);
        let maps: Vec<FarmMap> = flown.iter().filter_map(|f| f.farm_map.clone()).collect();
        let fused = fuse(&maps, &farm_frame(&plan));
        let estimates: Vec<BuoyEstimate> = fused.buoys.iter().map(|b| b.estimate.clone()).collect();
        // The simulated vehicles share one sea: sim-1's world holds the farm they all mapped.
        let (present, matched, _) = score_buoy_estimates(&scenario_for(&base, 1), 1, &estimates);
        let best_single = flown.iter().map(|f| f.matched).max().unwrap_or(0);
        for o in &fused.offsets {
            eprintln!(
                "{n} vehicles, {} laid on the others by ({:.2}, {:.2}) m turned {:.2} deg, {} buoys agreeing",
                o.vehicle_id, o.shift_m[0], o.shift_m[1], o.rotation_deg, o.matched
            );
        }
        for f in &flown {
            if let Some(map) = &f.farm_map {
                eprintln!(
                    "{n} vehicles, {}: {} buoys in its map, {} true ones within {BUOY_MATCH_M} m",
                    f.vehicle_id,
                    map.buoys.len(),
                    f.matched,
                );
            }
        }
        println!(
            "| {n} | {makespan:.0} | {:.2} | {:.2} | {} | {inspected}/{}{} | {} ({matched} of {present}) | {best_single} |",
            makespan / single_s,
            1.0 / n as f64,
            shares.join(", "),
            lines.len(),
            if all_completed {
                ""
            } else {
                " (not all completed)"
            },
            fused.buoys.len(),
        );
    }
    Ok(())
}

/// Allocate `plan`'s lines among `n` vehicles of `base` and fly each share.
fn fly(base: &Scenario, plan: &InspectionPlan, n: usize) -> anyhow::Result<Vec<Flown>> {
    let lines = farm_lines(plan);
    let frame = farm_frame(plan);
    let offers: Vec<FleetVehicle> = (1..=n)
        .map(|k| {
            let scenario = scenario_for(base, k);
            let (lat, lon) = scenario
                .frame()
                .to_geo(scenario.vehicle.start_n_m, scenario.vehicle.start_e_m);
            let (north_m, east_m) = frame.to_local(lat, lon);
            // What the simulated vehicle's profile says of its inspection.
            let inspection = vehicle_agent::harness::run::default_config(&scenario)
                .inspection
                .geometry();
            FleetVehicle {
                vehicle_id: gateway::simulated::vehicle_id(k),
                north_m,
                east_m,
                speed_mps: plan.speed_mps,
                usable_energy_wh: 0.0,
                power_w: 0.0,
                ready_s: ready_s(&lines, north_m, east_m, plan.speed_mps, &inspection),
                inspection,
            }
        })
        .collect();
    let allocation = allocate(&lines, &offers, &LineModel::sam(plan.standoff_m))?;
    let mut flown = Vec::new();
    for share in &allocation.shares {
        let k: usize = share
            .vehicle_id
            .trim_start_matches("sim-")
            .parse()
            .unwrap_or(1);
        let scenario = scenario_for(base, k);
        let mut mission = inspection_plan(&scenario);
        mission.body = PlanBody::Inspection(InspectionPlan {
            lines: Some(share.lines.clone()),
            ..plan.clone()
        });
        let report = run_mission(
            &scenario,
            k as u64,
            RunOptions {
                plan: Some(mission),
                ..RunOptions::default()
            },
        );
        // Lines end where the return begins.
        let return_s = report
            .events
            .iter()
            .find(|e| e.category == "progress" && e.text == "now on phase return")
            .map_or(report.sim_time_s, |e| {
                e.time_unix_s - report_start_s(&report)
            });
        let mine: Vec<_> = report
            .lines
            .iter()
            .filter(|l| share.lines.contains(&l.id))
            .collect();
        flown.push(Flown {
            vehicle_id: share.vehicle_id.clone(),
            lines: share.lines.clone(),
            lines_done_s: share.hold_s + return_s,
            inspected: mine
                .iter()
                .filter(|l| {
                    l.port_fraction >= INSPECTED_FRACTION
                        && l.starboard_fraction >= INSPECTED_FRACTION
                })
                .count(),
            completed: report.mission_complete,
            matched: report.buoys_mapped,
            // Named as the gateway names the vehicle (the harness's own name is the same for all).
            farm_map: report.farm_map.map(|m| FarmMap {
                vehicle_id: share.vehicle_id.clone(),
                ..m
            }),
        });
    }
    Ok(flown)
}

/// The vehicle clock at the mission's start: its first event's stamp (the plan's acceptance).
fn report_start_s(report: &vehicle_agent::harness::Report) -> f64 {
    report.events.first().map_or(0.0, |e| e.time_unix_s)
}
