//! A fleet inspection's lines shared among vehicles: every line of the farm to exactly one
//! vehicle, each vehicle's share a block of neighbouring lines (so vehicles work apart), the
//! latest finish (the makespan) as early as the model allows, no vehicle given more than its
//! battery covers, and vehicles held back at the start when two would be in one corridor at
//! once. Pure functions over the prior's layout; no I/O, no clock.
//!
//! # The cost model
//! Each vehicle flies its share as the on-board inspection does: both sides of each line, the
//! first along the line and the second back, swept across the farm (to starboard, each line's
//! port side first, or to port, its starboard side first), in the sweep whose first track starts
//! nearest where the vehicle starts. All at the vehicle's cruise speed:
//! - it is ready to leave after `ready_s` (its fixes and circuit, or nothing),
//! - transit in a straight line to its first track's start,
//! - each pass is the line's length, at `standoff_m` from the rope,
//! - each turn between two tracks `d` metres apart is `pi r + |d - 2 r|` metres (two quarter
//!   circles of the turn radius `r` and the straight between them, or the loop out and back
//!   when the tracks are closer than a turning circle),
//! - afterwards it goes back in a straight line to where it started; this counts against its
//!   battery but not in the makespan (the lines are done),
//! - energy is the vehicle's power at that speed times the time it moves (`ready_s` included;
//!   a vehicle held back waits at the surface and spends nothing in the model).
//!
//! # Corridors
//! Corridor `c` is the water between lines `c - 1` and `c`; corridor 0 is outside line 0 and
//! corridor `n` outside the last line. A pass along line `i`'s port side is in corridor `i`, its
//! starboard side in `i + 1`. Turns and transits lie beyond the lines' ends and are in none.
//! Two vehicles must not be in one corridor at the same time (the ropes leave no room to pass,
//! and two sidescans in one corridor blind each other).

use std::f64::consts::PI;

use protocol::farm_layout::PriorLine;
use protocol::{InspectionGeometry, InspectionPlan};
use serde::Serialize;
use thiserror::Error;

/// Most vehicles one allocation takes: the allocator's search grows with the fleet squared.
pub const MAX_FLEET: usize = 64;
/// Most rounds of holding vehicles back before the allocator gives up on the corridors.
const MAX_STAGGER_ROUNDS: usize = 1_000;
/// Improvements below this are noise in float arithmetic, s.
const EPS_S: f64 = 1e-6;

/// A vehicle offered for a fleet inspection, in the farm's local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetVehicle {
    pub vehicle_id: String,
    /// Where it starts its lines from (now, or the end of its circuit), m north of the origin.
    pub north_m: f64,
    pub east_m: f64,
    /// Cruise speed on the lines and between them.
    pub speed_mps: f64,
    /// Energy it may spend on this inspection (the reserve already taken off).
    pub usable_energy_wh: f64,
    /// Power drawn at cruise speed, sensors included.
    pub power_w: f64,
    /// Time before it can leave for its first line (fixes, its circuit), s; spent at `power_w`.
    pub ready_s: f64,
    /// How its inspection reaches and rounds the farm (its profile's; SAM's when it does not
    /// say), for its way in and out.
    pub inspection: InspectionGeometry,
}

/// How the lines are flown, shared by every vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineModel {
    /// Distance from the rope on each side, m (the plan's `standoff_m`).
    pub standoff_m: f64,
    /// The vehicle's smallest turn radius, m.
    pub turn_radius_m: f64,
    /// Two vehicles' times in one corridor must be at least this far apart, s.
    pub corridor_clearance_s: f64,
}

impl LineModel {
    /// SAM's figures: a 5 m turn radius, a minute between two vehicles in a corridor.
    pub fn sam(standoff_m: f64) -> Self {
        Self {
            standoff_m,
            turn_radius_m: 5.0,
            corridor_clearance_s: 60.0,
        }
    }
}

/// A stretch of time one vehicle spends in one corridor, s from the allocation's start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CorridorWindow {
    pub corridor: usize,
    pub from_s: f64,
    pub to_s: f64,
}

/// One vehicle's share and its schedule under the cost model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleShare {
    pub vehicle_id: String,
    /// Its lines (layout indices) in the order it flies them.
    pub lines: Vec<usize>,
    /// How long it is held back before it leaves, s (to keep out of another's corridor).
    pub hold_s: f64,
    /// When it starts its first line, s from the allocation's start.
    pub first_line_s: f64,
    /// When it ends its last line, s.
    pub finish_s: f64,
    /// What the share costs its battery, return included, Wh.
    pub energy_wh: f64,
    /// Its passes' corridors, in time order.
    pub windows: Vec<CorridorWindow>,
}

impl VehicleShare {
    /// The vehicle's inspection plan: `base` (the whole farm's) with this share's lines.
    pub fn plan(&self, base: &InspectionPlan) -> InspectionPlan {
        InspectionPlan {
            lines: Some(self.lines.clone()),
            ..base.clone()
        }
    }
}

/// Every line given out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Allocation {
    /// One share per vehicle that has lines, in the fleet's order across the farm.
    pub shares: Vec<VehicleShare>,
    /// Vehicles given no line (not needed, or their battery covers none).
    pub idle: Vec<String>,
    /// The latest finish, s.
    pub makespan_s: f64,
}

/// Two vehicles in one corridor at once.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorridorConflict {
    pub corridor: usize,
    pub first: String,
    pub second: String,
    /// When the two windows (widened by the clearance) overlap, s.
    pub from_s: f64,
    pub to_s: f64,
}

/// Why no allocation was made; each names what is wrong.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AllocationError {
    #[error("no vehicles to allocate to")]
    NoVehicles,
    #[error("{count} vehicles exceed the limit of {limit}")]
    TooManyVehicles { count: usize, limit: usize },
    #[error("the farm has no lines")]
    NoLines,
    #[error("line {line}: its ends are not finite numbers, or it has no length")]
    BadLine { line: usize },
    #[error("the line model's {field} is not usable")]
    BadModel { field: &'static str },
    #[error("vehicle {vehicle_id:?}: {field} is not usable")]
    BadVehicle {
        vehicle_id: String,
        field: &'static str,
    },
    #[error("vehicle {0:?} is offered twice")]
    DuplicateVehicle(String),
    #[error("vehicle {vehicle_id:?}: line {line} is not a line of the farm, or listed twice")]
    BadShare { vehicle_id: String, line: usize },
    #[error("vehicle {vehicle_id:?}: its share needs {needed_wh:.0} Wh, it has {usable_wh:.0} Wh (the fleet's batteries cannot cover the farm)")]
    BatteryShort {
        vehicle_id: String,
        needed_wh: f64,
        usable_wh: f64,
    },
    #[error("the fleet's batteries cannot cover the farm")]
    Uncovered,
    #[error("vehicles could not be kept out of each other's corridors")]
    CorridorsUnresolved,
}

/// A line as the model sees it: start and end (north/east m), the unit vector to starboard of its
/// direction, and its length, m.
type LineGeometry = ([f64; 2], [f64; 2], [f64; 2], f64);

/// The lines' geometry the model needs, checked once.
struct Farm {
    lines: Vec<LineGeometry>,
    standoff_m: f64,
}

impl Farm {
    fn new(lines: &[PriorLine], model: &LineModel) -> Result<Self, AllocationError> {
        if lines.is_empty() {
            return Err(AllocationError::NoLines);
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(model.standoff_m) {
            return Err(AllocationError::BadModel {
                field: "standoff_m",
            });
        }
        if !(model.turn_radius_m.is_finite() && model.turn_radius_m >= 0.0) {
            return Err(AllocationError::BadModel {
                field: "turn_radius_m",
            });
        }
        if !(model.corridor_clearance_s.is_finite() && model.corridor_clearance_s >= 0.0) {
            return Err(AllocationError::BadModel {
                field: "corridor_clearance_s",
            });
        }
        let lines = lines
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let (s, e) = (
                    [l.start_ne_m.0, l.start_ne_m.1],
                    [l.end_ne_m.0, l.end_ne_m.1],
                );
                let len = (e[0] - s[0]).hypot(e[1] - s[1]);
                if !positive(len) || !s.iter().chain(&e).all(|x| x.is_finite()) {
                    return Err(AllocationError::BadLine { line: i });
                }
                let along = [(e[0] - s[0]) / len, (e[1] - s[1]) / len];
                Ok((s, e, [-along[1], along[0]], len))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            lines,
            standoff_m: model.standoff_m,
        })
    }

    fn n(&self) -> usize {
        self.lines.len()
    }

    /// A point of line `i`'s track on a side (`starboard`) at its start (`at_start`) or end.
    fn track_end(&self, i: usize, starboard: bool, at_start: bool) -> [f64; 2] {
        let (s, e, across, _) = self.lines[i];
        let p = if at_start { s } else { e };
        let k = if starboard {
            self.standoff_m
        } else {
            -self.standoff_m
        };
        [p[0] + k * across[0], p[1] + k * across[1]]
    }

    /// The turn from line `lo`'s starboard track to line `hi`'s port track at the near end.
    fn gap_m(&self, lo: usize, hi: usize, at_start: bool, r: f64) -> f64 {
        turn_m(
            dist(
                self.track_end(lo, true, at_start),
                self.track_end(hi, false, at_start),
            ),
            r,
        )
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// A turn between tracks `d_m` apart with turn radius `r_m`, m.
fn turn_m(d_m: f64, r_m: f64) -> f64 {
    PI * r_m + (d_m - 2.0 * r_m).abs()
}

/// A sweep: across the farm to starboard (`ascending`) or to port, each line's first side
/// starting at its start (`forward`) or at its end.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sweep {
    ascending: bool,
    forward: bool,
}

const SWEEPS: [Sweep; 4] = [
    Sweep {
        ascending: true,
        forward: true,
    },
    Sweep {
        ascending: true,
        forward: false,
    },
    Sweep {
        ascending: false,
        forward: true,
    },
    Sweep {
        ascending: false,
        forward: false,
    },
];

impl Sweep {
    /// The first track's start and the last track's end for a share spanning `lo..=hi`.
    fn ends(&self, farm: &Farm, lo: usize, hi: usize) -> ([f64; 2], [f64; 2]) {
        if self.ascending {
            (
                farm.track_end(lo, false, self.forward),
                farm.track_end(hi, true, self.forward),
            )
        } else {
            (
                farm.track_end(hi, true, self.forward),
                farm.track_end(lo, false, self.forward),
            )
        }
    }

    /// The sweep the on-board inspection picks: the first track starting nearest `from`, ties
    /// to the whole-farm order.
    fn nearest(farm: &Farm, lo: usize, hi: usize, from: [f64; 2]) -> Sweep {
        let mut best = SWEEPS[0];
        let mut best_d = f64::INFINITY;
        for sweep in SWEEPS {
            let d = dist(sweep.ends(farm, lo, hi).0, from);
            if d < best_d - 1e-6 {
                best = sweep;
                best_d = d;
            }
        }
        best
    }
}

/// Prefix sums that price any block of neighbouring lines in O(1).
struct BlockCosts {
    /// Sum over lines before `i` of both sides and the turn between them, m.
    lines_m: Vec<f64>,
    /// Sum of the turns between lines `j` and `j + 1` for `j < i`, at the starts and at the ends.
    gaps_start_m: Vec<f64>,
    gaps_end_m: Vec<f64>,
}

impl BlockCosts {
    fn new(farm: &Farm, r: f64) -> Self {
        let n = farm.n();
        let mut lines_m = vec![0.0; n + 1];
        let mut gaps_start_m = vec![0.0; n];
        let mut gaps_end_m = vec![0.0; n];
        for i in 0..n {
            lines_m[i + 1] = lines_m[i] + 2.0 * farm.lines[i].3 + turn_m(2.0 * farm.standoff_m, r);
            if i + 1 < n {
                gaps_start_m[i + 1] = gaps_start_m[i] + farm.gap_m(i, i + 1, true, r);
                gaps_end_m[i + 1] = gaps_end_m[i] + farm.gap_m(i, i + 1, false, r);
            }
        }
        Self {
            lines_m,
            gaps_start_m,
            gaps_end_m,
        }
    }

    /// Metres flown from the first track's start to the last track's end over `lo..=hi`.
    fn block_m(&self, lo: usize, hi: usize, forward: bool) -> f64 {
        let gaps = if forward {
            &self.gaps_start_m
        } else {
            &self.gaps_end_m
        };
        self.lines_m[hi + 1] - self.lines_m[lo] + gaps[hi] - gaps[lo]
    }
}

fn check_vehicles(vehicles: &[FleetVehicle]) -> Result<(), AllocationError> {
    if vehicles.is_empty() {
        return Err(AllocationError::NoVehicles);
    }
    if vehicles.len() > MAX_FLEET {
        return Err(AllocationError::TooManyVehicles {
            count: vehicles.len(),
            limit: MAX_FLEET,
        });
    }
    for (i, v) in vehicles.iter().enumerate() {
        check_vehicle(v)?;
        if vehicles[..i].iter().any(|o| o.vehicle_id == v.vehicle_id) {
            return Err(AllocationError::DuplicateVehicle(v.vehicle_id.clone()));
        }
    }
    Ok(())
}

fn check_vehicle(v: &FleetVehicle) -> Result<(), AllocationError> {
    let bad = |field| {
        Err(AllocationError::BadVehicle {
            vehicle_id: v.vehicle_id.clone(),
            field,
        })
    };
    if v.vehicle_id.trim().is_empty() {
        return bad("vehicle_id");
    }
    if !(v.north_m.is_finite() && v.east_m.is_finite()) {
        return bad("position");
    }
    if !(v.speed_mps.is_finite() && v.speed_mps > 0.0) {
        return bad("speed_mps");
    }
    let non_negative = |x: f64| x.is_finite() && x >= 0.0;
    if !non_negative(v.usable_energy_wh) {
        return bad("usable_energy_wh");
    }
    if !non_negative(v.power_w) {
        return bad("power_w");
    }
    if !non_negative(v.ready_s) {
        return bad("ready_s");
    }
    Ok(())
}

/// Finish time and energy of vehicle `v` flying the block `lo..=hi`, not held back.
fn block_cost(
    farm: &Farm,
    costs: &BlockCosts,
    v: &FleetVehicle,
    lo: usize,
    hi: usize,
) -> (f64, f64) {
    let from = [v.north_m, v.east_m];
    let sweep = Sweep::nearest(farm, lo, hi, from);
    let (first, last) = sweep.ends(farm, lo, hi);
    let moving_m = dist(from, first) + costs.block_m(lo, hi, sweep.forward);
    let finish_s = v.ready_s + moving_m / v.speed_mps;
    let energy_wh = v.power_w * (finish_s + dist(last, from) / v.speed_mps) / 3600.0;
    (finish_s, energy_wh)
}

/// The schedule of vehicle `v` flying `share` (layout indices, any order: it is flown as the
/// vehicle flies it, sorted and swept from the nearer end), held back `hold_s` before leaving.
/// For shares made by hand; [`allocate`] gives its own shares' schedules.
pub fn schedule(
    lines: &[PriorLine],
    model: &LineModel,
    v: &FleetVehicle,
    share: &[usize],
    hold_s: f64,
) -> Result<VehicleShare, AllocationError> {
    let farm = Farm::new(lines, model)?;
    check_vehicle(v)?;
    let mut sorted = share.to_vec();
    sorted.sort_unstable();
    for (i, &line) in sorted.iter().enumerate() {
        if line >= farm.n() || (i > 0 && sorted[i - 1] == line) {
            return Err(AllocationError::BadShare {
                vehicle_id: v.vehicle_id.clone(),
                line,
            });
        }
    }
    if !(hold_s.is_finite() && hold_s >= 0.0) {
        return Err(AllocationError::BadVehicle {
            vehicle_id: v.vehicle_id.clone(),
            field: "hold_s",
        });
    }
    Ok(walk(&farm, model, v, &sorted, hold_s))
}

/// Fly `sorted` (ascending, distinct, non-empty or not) pass by pass.
fn walk(
    farm: &Farm,
    model: &LineModel,
    v: &FleetVehicle,
    sorted: &[usize],
    hold_s: f64,
) -> VehicleShare {
    let r = model.turn_radius_m;
    let from = [v.north_m, v.east_m];
    let (Some(&lo), Some(&hi)) = (sorted.first(), sorted.last()) else {
        return VehicleShare {
            vehicle_id: v.vehicle_id.clone(),
            lines: Vec::new(),
            hold_s,
            first_line_s: hold_s + v.ready_s,
            finish_s: 0.0,
            energy_wh: 0.0,
            windows: Vec::new(),
        };
    };
    let sweep = Sweep::nearest(farm, lo, hi, from);
    let order: Vec<usize> = if sweep.ascending {
        sorted.to_vec()
    } else {
        sorted.iter().rev().copied().collect()
    };
    let (first, last) = sweep.ends(farm, lo, hi);
    let speed = v.speed_mps;
    let mut t = hold_s + v.ready_s + dist(from, first) / speed;
    let first_line_s = t;
    let mut moving_s = v.ready_s + dist(from, first) / speed;
    let mut windows = Vec::with_capacity(2 * order.len());
    for (k, &line) in order.iter().enumerate() {
        let pass_s = farm.lines[line].3 / speed;
        // To starboard each line's port side comes first; to port its starboard side.
        let sides = if sweep.ascending {
            [line, line + 1]
        } else {
            [line + 1, line]
        };
        let inner_turn_s = turn_m(2.0 * farm.standoff_m, r) / speed;
        for (j, corridor) in sides.into_iter().enumerate() {
            windows.push(CorridorWindow {
                corridor,
                from_s: t,
                to_s: t + pass_s,
            });
            t += pass_s;
            moving_s += pass_s;
            if j == 0 {
                t += inner_turn_s;
                moving_s += inner_turn_s;
            }
        }
        if let Some(&next) = order.get(k + 1) {
            let gap_s = farm.gap_m(line.min(next), line.max(next), sweep.forward, r) / speed;
            t += gap_s;
            moving_s += gap_s;
        }
    }
    let energy_wh = v.power_w * (moving_s + dist(last, from) / speed) / 3600.0;
    VehicleShare {
        vehicle_id: v.vehicle_id.clone(),
        lines: order,
        hold_s,
        first_line_s,
        finish_s: t,
        energy_wh,
        windows,
    }
}

/// Every pair of vehicles in one corridor at once, counting `clearance_s` between them.
pub fn conflicts(shares: &[VehicleShare], clearance_s: f64) -> Vec<CorridorConflict> {
    overlaps(shares, clearance_s)
        .into_iter()
        .map(|(i, j, wa, wb)| CorridorConflict {
            corridor: wa.corridor,
            first: shares[i].vehicle_id.clone(),
            second: shares[j].vehicle_id.clone(),
            from_s: wa.from_s.max(wb.from_s - clearance_s.max(0.0)),
            to_s: wa.to_s.min(wb.to_s + clearance_s.max(0.0)),
        })
        .collect()
}

/// The overlapping windows: (share, other share, its window, the other's window).
fn overlaps(
    shares: &[VehicleShare],
    clearance_s: f64,
) -> Vec<(usize, usize, CorridorWindow, CorridorWindow)> {
    let clearance_s = if clearance_s.is_finite() {
        clearance_s.max(0.0)
    } else {
        0.0
    };
    let mut found = Vec::new();
    for (i, a) in shares.iter().enumerate() {
        for (j, b) in shares.iter().enumerate().skip(i + 1) {
            for wa in &a.windows {
                for wb in b.windows.iter().filter(|w| w.corridor == wa.corridor) {
                    if wa.from_s.max(wb.from_s - clearance_s) < wa.to_s.min(wb.to_s + clearance_s) {
                        found.push((i, j, *wa, *wb));
                    }
                }
            }
        }
    }
    found
}

/// Split `farm`'s lines into contiguous blocks, one per vehicle in `order` (possibly empty),
/// minimising the latest finish; blocks a battery cannot cover are not considered unless
/// `ignore_battery`. Returns the makespan and each vehicle's block (`None` for no lines).
#[allow(clippy::type_complexity)] // (makespan, per vehicle an optional block), used twice
fn best_blocks(
    farm: &Farm,
    costs: &BlockCosts,
    vehicles: &[FleetVehicle],
    order: &[usize],
    ignore_battery: bool,
) -> Option<(f64, Vec<Option<(usize, usize)>>)> {
    let n = farm.n();
    let m = order.len();
    // best[j][k]: the least makespan of lines 0..k by the first j vehicles of `order`.
    let mut best = vec![vec![f64::INFINITY; n + 1]; m + 1];
    let mut cut = vec![vec![0usize; n + 1]; m + 1];
    best[0][0] = 0.0;
    for j in 1..=m {
        let v = &vehicles[order[j - 1]];
        for k in 0..=n {
            // Vehicle j takes lines i..k (none when i == k).
            for i in 0..=k {
                let before = best[j - 1][i];
                if !before.is_finite() {
                    continue;
                }
                let cost = if i == k {
                    0.0
                } else {
                    let (finish_s, energy_wh) = block_cost(farm, costs, v, i, k - 1);
                    if !ignore_battery && energy_wh > v.usable_energy_wh {
                        continue;
                    }
                    finish_s
                };
                let span = before.max(cost);
                // Ties keep the first split found: the later vehicle takes the most lines.
                if span < best[j][k] - EPS_S {
                    best[j][k] = span;
                    cut[j][k] = i;
                }
            }
        }
    }
    if !best[m][n].is_finite() {
        return None;
    }
    let mut blocks = vec![None; m];
    let mut k = n;
    for j in (1..=m).rev() {
        let i = cut[j][k];
        if i < k {
            blocks[j - 1] = Some((i, k - 1));
        }
        k = i;
    }
    Some((best[m][n], blocks))
}

/// Allocate every line of `lines` (the prior's layout, in its order) to one of `vehicles`.
///
/// Each vehicle gets a block of neighbouring lines: the blocks are the best split for the fleet
/// taken in its order across the farm (exact for that order, by dynamic programming over the
/// cost model), and the order is then improved by swapping neighbours while that shortens the
/// makespan. A vehicle whose battery cannot cover a block is given a smaller one or none;
/// when the fleet cannot cover the farm at all, the error names the vehicle short by most.
/// Vehicles that would share a corridor at once are held back at the start, each until the
/// other has left it.
pub fn allocate(
    lines: &[PriorLine],
    vehicles: &[FleetVehicle],
    model: &LineModel,
) -> Result<Allocation, AllocationError> {
    let farm = Farm::new(lines, model)?;
    check_vehicles(vehicles)?;
    let costs = BlockCosts::new(&farm, model.turn_radius_m);
    // The fleet in its order across the farm (to starboard of line 0's direction).
    let (s0, _, across, _) = farm.lines[0];
    let across_of =
        |v: &FleetVehicle| (v.north_m - s0[0]) * across[0] + (v.east_m - s0[1]) * across[1];
    let mut order: Vec<usize> = (0..vehicles.len()).collect();
    order.sort_by(|&a, &b| across_of(&vehicles[a]).total_cmp(&across_of(&vehicles[b])));

    let Some((mut makespan, mut blocks)) = best_blocks(&farm, &costs, vehicles, &order, false)
    else {
        return Err(battery_short(&farm, &costs, vehicles, &order));
    };
    // Local improvement: swap neighbours in the order while the makespan shrinks.
    let mut improved = true;
    let mut rounds = 0;
    while improved && rounds < vehicles.len() * vehicles.len() {
        improved = false;
        rounds += 1;
        for j in 0..order.len().saturating_sub(1) {
            order.swap(j, j + 1);
            match best_blocks(&farm, &costs, vehicles, &order, false) {
                Some((span, b)) if span < makespan - EPS_S => {
                    makespan = span;
                    blocks = b;
                    improved = true;
                }
                _ => order.swap(j, j + 1),
            }
        }
    }

    let mut shares = Vec::new();
    let mut idle = Vec::new();
    for (j, block) in blocks.iter().enumerate() {
        let v = &vehicles[order[j]];
        match block {
            Some((lo, hi)) => {
                let share: Vec<usize> = (*lo..=*hi).collect();
                shares.push(walk(&farm, model, v, &share, 0.0));
            }
            None => idle.push(v.vehicle_id.clone()),
        }
    }
    stagger(&farm, model, vehicles, &mut shares)?;
    let makespan_s = shares.iter().map(|s| s.finish_s).fold(0.0, f64::max);
    Ok(Allocation {
        shares,
        idle,
        makespan_s,
    })
}

/// Hold vehicles back until no two share a corridor at once: in each conflict, the vehicle that
/// enters the corridor later waits until the other has left it (and the clearance passed).
fn stagger(
    farm: &Farm,
    model: &LineModel,
    vehicles: &[FleetVehicle],
    shares: &mut [VehicleShare],
) -> Result<(), AllocationError> {
    for _ in 0..MAX_STAGGER_ROUNDS {
        let Some(&(i, j, wi, wj)) = overlaps(shares, model.corridor_clearance_s).first() else {
            return Ok(());
        };
        // The later one into the corridor waits (the second on a tie).
        let (late, late_w, early_w) = if wj.from_s >= wi.from_s {
            (j, wj, wi)
        } else {
            (i, wi, wj)
        };
        let wait_s = (early_w.to_s + model.corridor_clearance_s - late_w.from_s).max(0.0) + EPS_S;
        let Some(v) = vehicles
            .iter()
            .find(|v| v.vehicle_id == shares[late].vehicle_id)
        else {
            return Err(AllocationError::CorridorsUnresolved);
        };
        let mut sorted = shares[late].lines.clone();
        sorted.sort_unstable();
        let hold_s = shares[late].hold_s + wait_s;
        shares[late] = walk(farm, model, v, &sorted, hold_s);
    }
    Err(AllocationError::CorridorsUnresolved)
}

/// The fleet cannot cover the farm: the vehicle in the battery-blind best split whose share
/// exceeds its battery by the largest share of it.
fn battery_short(
    farm: &Farm,
    costs: &BlockCosts,
    vehicles: &[FleetVehicle],
    order: &[usize],
) -> AllocationError {
    let mut worst: Option<(f64, AllocationError)> = None;
    if let Some((_, blocks)) = best_blocks(farm, costs, vehicles, order, true) {
        for (j, block) in blocks.iter().enumerate() {
            let v = &vehicles[order[j]];
            let Some((lo, hi)) = block else { continue };
            let (_, needed_wh) = block_cost(farm, costs, v, *lo, *hi);
            let over = needed_wh / v.usable_energy_wh.max(1e-9);
            if needed_wh > v.usable_energy_wh && worst.as_ref().is_none_or(|(w, _)| over > *w) {
                worst = Some((
                    over,
                    AllocationError::BatteryShort {
                        vehicle_id: v.vehicle_id.clone(),
                        needed_wh,
                        usable_wh: v.usable_energy_wh,
                    },
                ));
            }
        }
    }
    worst.map_or(AllocationError::Uncovered, |(_, e)| e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use protocol::geo::LocalFrame;
    use protocol::FarmPrior;

    /// The commercial scenario's farm (`vehicle-agent/sim/scenarios/commercial.toml`): 8 lines
    /// of 200 m, 8 m apart, heading 35 deg, centred 200 m north and 150 m east.
    fn commercial() -> Vec<PriorLine> {
        farm(8, 200.0, 8.0, 35.0)
    }

    fn farm(lines: usize, length_m: f64, spacing_m: f64, heading_deg: f64) -> Vec<PriorLine> {
        let frame = LocalFrame::new(58.249721, 11.44624);
        let (center_lat, center_lon) = frame.to_geo(200.0, 150.0);
        FarmPrior {
            center_lat,
            center_lon,
            heading_deg,
            lines,
            line_length_m: length_m,
            spacing_m,
            buoys_per_line: 11,
            rope_depth_m: 2.0,
        }
        .layout(&frame)
    }

    fn sam(id: &str, north_m: f64, east_m: f64) -> FleetVehicle {
        FleetVehicle {
            vehicle_id: id.into(),
            north_m,
            east_m,
            speed_mps: 1.0,
            usable_energy_wh: 500.0,
            power_w: 60.0,
            ready_s: 0.0,
            inspection: InspectionGeometry::SAM,
        }
    }

    fn model() -> LineModel {
        LineModel::sam(3.0)
    }

    fn assigned_once(a: &Allocation, n: usize) -> bool {
        let mut all: Vec<usize> = a.shares.iter().flat_map(|s| s.lines.clone()).collect();
        all.sort_unstable();
        all == (0..n).collect::<Vec<_>>()
    }

    #[test]
    fn one_vehicle_gets_every_line_swept_from_its_near_end() {
        let lines = commercial();
        let a = allocate(&lines, &[sam("a", 50.0, 100.0)], &model()).expect("allocates");
        assert_eq!(a.shares.len(), 1);
        // From south of the lines' starts, line 7's starboard track starts nearest: to port.
        assert_eq!(a.shares[0].lines, (0..8).rev().collect::<Vec<_>>());
        assert_eq!(a.shares[0].windows.len(), 16);
        // Both sides of 8 lines of 200 m at 1 m/s, and more for the turns and transit.
        assert!(
            a.makespan_s > 3200.0 && a.makespan_s < 4500.0,
            "{}",
            a.makespan_s
        );
        assert!(a.idle.is_empty());
    }

    #[test]
    fn the_block_prices_agree_with_flying_the_block_pass_by_pass() {
        let lines = commercial();
        let farm = Farm::new(&lines, &model()).expect("farm");
        let costs = BlockCosts::new(&farm, model().turn_radius_m);
        let v = FleetVehicle {
            ready_s: 100.0,
            ..sam("a", 400.0, 300.0)
        };
        for lo in 0..8 {
            for hi in lo..8 {
                let (finish_s, energy_wh) = block_cost(&farm, &costs, &v, lo, hi);
                let walked = walk(&farm, &model(), &v, &(lo..=hi).collect::<Vec<_>>(), 0.0);
                assert!((walked.finish_s - finish_s).abs() < 1e-6, "{lo}..{hi}");
                assert!((walked.energy_wh - energy_wh).abs() < 1e-6, "{lo}..{hi}");
            }
        }
    }

    #[test]
    fn two_vehicles_take_a_block_each_from_their_own_side_and_keep_apart() {
        let lines = commercial();
        // One by line 0's start, one off the far side of line 7.
        let farm = Farm::new(&lines, &model()).expect("farm");
        let p0 = farm.track_end(0, false, true);
        let p7 = farm.track_end(7, true, true);
        let vehicles = [
            sam("east", p7[0] + 10.0, p7[1] + 10.0),
            sam("west", p0[0] - 10.0, p0[1] - 10.0),
        ];
        let a = allocate(&lines, &vehicles, &model()).expect("allocates");
        assert!(assigned_once(&a, 8));
        let of = |id: &str| {
            let mut l = a
                .shares
                .iter()
                .find(|s| s.vehicle_id == id)
                .expect("a share")
                .lines
                .clone();
            l.sort_unstable();
            l
        };
        assert_eq!(of("west"), [0, 1, 2, 3]);
        assert_eq!(of("east"), [4, 5, 6, 7]);
        assert!(conflicts(&a.shares, model().corridor_clearance_s).is_empty());
    }

    #[test]
    fn vehicles_that_would_meet_in_a_corridor_are_held_back() {
        let lines = farm(2, 100.0, 10.0, 0.0);
        let farm_g = Farm::new(&lines, &model()).expect("farm");
        // Two vehicles each flying one line, the shared corridor 1 between the lines: if both
        // start together, line 0's second side and line 1's first are in corridor 1 at once.
        let start0 = farm_g.track_end(0, false, true);
        let start1 = farm_g.track_end(1, false, true);
        let va = sam("a", start0[0], start0[1]);
        let vb = sam("b", start1[0], start1[1]);
        let s0 = schedule(&lines, &model(), &va, &[0], 0.0).expect("schedule");
        let s1 = schedule(&lines, &model(), &vb, &[1], 0.0).expect("schedule");
        assert!(!conflicts(&[s0, s1], model().corridor_clearance_s).is_empty());
        let alloc = allocate(&lines, &[va, vb], &model()).expect("allocates");
        assert!(assigned_once(&alloc, 2));
        assert!(conflicts(&alloc.shares, model().corridor_clearance_s).is_empty());
    }

    #[test]
    fn a_battery_that_covers_little_gets_little_and_a_fleet_that_cannot_cover_is_named() {
        let lines = commercial();
        let small = FleetVehicle {
            usable_energy_wh: 15.0,
            ..sam("small", 50.0, 100.0)
        };
        let big = FleetVehicle {
            usable_energy_wh: 500.0,
            ..sam("big", 50.0, 100.0)
        };
        let a = allocate(&lines, &[small.clone(), big.clone()], &model()).expect("allocates");
        assert!(assigned_once(&a, 8));
        for s in &a.shares {
            let usable = if s.vehicle_id == "small" { 15.0 } else { 500.0 };
            assert!(s.energy_wh <= usable + 1e-9, "{s:?}");
        }
        let weak = FleetVehicle {
            usable_energy_wh: 20.0,
            ..big
        };
        match allocate(&lines, &[small, weak], &model()) {
            Err(AllocationError::BatteryShort { vehicle_id, .. }) => {
                assert!(vehicle_id == "small" || vehicle_id == "big", "{vehicle_id}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_input_is_refused_naming_what_is_wrong() {
        let lines = commercial();
        assert_eq!(
            allocate(&lines, &[], &model()),
            Err(AllocationError::NoVehicles)
        );
        assert_eq!(
            allocate(&[], &[sam("a", 0.0, 0.0)], &model()),
            Err(AllocationError::NoLines)
        );
        let nan = FleetVehicle {
            speed_mps: f64::NAN,
            ..sam("a", 0.0, 0.0)
        };
        assert_eq!(
            allocate(&lines, &[nan], &model()),
            Err(AllocationError::BadVehicle {
                vehicle_id: "a".into(),
                field: "speed_mps"
            })
        );
        assert_eq!(
            allocate(&lines, &[sam("a", 0.0, 0.0), sam("a", 1.0, 0.0)], &model()),
            Err(AllocationError::DuplicateVehicle("a".into()))
        );
        let bad_model = LineModel {
            standoff_m: -1.0,
            ..model()
        };
        assert!(matches!(
            allocate(&lines, &[sam("a", 0.0, 0.0)], &bad_model),
            Err(AllocationError::BadModel { .. })
        ));
        assert!(matches!(
            schedule(&lines, &model(), &sam("a", 0.0, 0.0), &[3, 3], 0.0),
            Err(AllocationError::BadShare { line: 3, .. })
        ));
        assert!(matches!(
            schedule(&lines, &model(), &sam("a", 0.0, 0.0), &[8], 0.0),
            Err(AllocationError::BadShare { line: 8, .. })
        ));
    }

    #[test]
    fn a_share_becomes_the_vehicles_inspection_plan() {
        let lines = commercial();
        let a = allocate(&lines, &[sam("a", 50.0, 100.0)], &model()).expect("allocates");
        let frame = LocalFrame::new(58.249721, 11.44624);
        let (center_lat, center_lon) = frame.to_geo(200.0, 150.0);
        let base = InspectionPlan {
            farm: FarmPrior {
                center_lat,
                center_lon,
                heading_deg: 35.0,
                lines: 8,
                line_length_m: 200.0,
                spacing_m: 8.0,
                buoys_per_line: 11,
                rope_depth_m: 2.0,
            },
            depth_m: 1.5,
            speed_mps: 1.0,
            standoff_m: 3.0,
            lines: None,
            transit_depth_m: None,
        };
        let plan = a.shares[0].plan(&base);
        assert_eq!(plan.lines, Some(a.shares[0].lines.clone()));
        assert_eq!(plan.farm, base.farm);
    }

    fn makespan(n: usize) -> f64 {
        let lines = commercial();
        let fleet: Vec<FleetVehicle> = (0..n)
            .map(|i| sam(&format!("v{i}"), 50.0, 100.0 + 10.0 * i as f64))
            .collect();
        allocate(&lines, &fleet, &model())
            .expect("allocates")
            .makespan_s
    }

    #[test]
    fn n_identical_vehicles_finish_in_about_one_nth_of_the_time() {
        let one = makespan(1);
        for n in [2, 3, 6] {
            let span = makespan(n);
            // Blocks of whole lines (8 lines among 3 or 6 vehicles leave some with more),
            // transits and the corridor holds keep it above 1/N; never above twice it.
            let ideal = one / n as f64;
            assert!(
                span < 2.2 * ideal && span >= 0.99 * ideal,
                "{n}: {span} of {one}"
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn every_line_once_no_battery_over_and_no_corridor_shared(
            n_lines in 1usize..14,
            spacing in 3.0..20.0f64,
            length in 10.0..300.0f64,
            heading in -180.0..180.0f64,
            fleet in prop::collection::vec(
                (-300.0..300.0f64, -300.0..300.0f64, 0.5..2.0f64, 20.0..800.0f64, 20.0..120.0f64, 0.0..600.0f64),
                1..7,
            ),
        ) {
            let lines = farm(n_lines, length, spacing, heading);
            let vehicles: Vec<FleetVehicle> = fleet
                .iter()
                .enumerate()
                .map(|(i, &(dn, de, speed, energy, power, ready))| FleetVehicle {
                    vehicle_id: format!("v{i}"),
                    north_m: 200.0 + dn,
                    east_m: 150.0 + de,
                    speed_mps: speed,
                    usable_energy_wh: energy,
                    power_w: power,
                    ready_s: ready,
                    inspection: InspectionGeometry::SAM,
                })
                .collect();
            match allocate(&lines, &vehicles, &model()) {
                Ok(a) => {
                    prop_assert!(assigned_once(&a, n_lines));
                    for s in &a.shares {
                        let v = vehicles.iter().find(|v| v.vehicle_id == s.vehicle_id).expect("known");
                        prop_assert!(s.energy_wh <= v.usable_energy_wh + 1e-9);
                        prop_assert!(!s.lines.is_empty());
                        // A contiguous block, flown in one sweep.
                        let mut sorted = s.lines.clone();
                        sorted.sort_unstable();
                        prop_assert!(sorted.windows(2).all(|w| w[1] == w[0] + 1));
                        prop_assert!(s.finish_s <= a.makespan_s + 1e-9);
                    }
                    prop_assert_eq!(a.shares.len() + a.idle.len(), vehicles.len());
                    prop_assert!(conflicts(&a.shares, model().corridor_clearance_s).is_empty());
                }
                Err(AllocationError::BatteryShort { vehicle_id, needed_wh, usable_wh }) => {
                    prop_assert!(vehicles.iter().any(|v| v.vehicle_id == vehicle_id));
                    prop_assert!(needed_wh > usable_wh);
                }
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }
}
