//! The shapes the inspection steers by: a farm line, a pass along one side of it, and the circuit
//! round the prior farm with the point of the fix before it. Pure geometry in the local frame.

use protocol::PlanPoint;
use protocol::Side;

use crate::mission::LocalInspection;
use crate::perception::farm_circuit;
use hardware::pose::PoseEstimate;

/// A straight farm line, ends ordered along the farm heading (north_m, east_m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineGeom {
    pub start: [f64; 2],
    pub end: [f64; 2],
}

impl LineGeom {
    pub fn length_m(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }
    pub fn heading_rad(&self) -> f64 {
        (self.end[1] - self.start[1]).atan2(self.end[0] - self.start[0])
    }
    /// Shifted by `d_m` to starboard of its heading.
    pub fn shifted(&self, d_m: f64) -> LineGeom {
        let h = self.heading_rad();
        let (dn, de) = (-h.sin() * d_m, h.cos() * d_m);
        LineGeom {
            start: [self.start[0] + dn, self.start[1] + de],
            end: [self.end[0] + dn, self.end[1] + de],
        }
    }
}

/// One pass along a line: which line, on which side of its rope, in which direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pass {
    pub line: usize,
    /// The vehicle keeps to starboard of the rope looking along the farm heading (else port).
    pub starboard: bool,
    /// Travels along the farm heading (else against it).
    pub forward: bool,
}

impl Pass {
    /// Every line on both sides, in the order flown: line i to port going along the heading,
    /// a 180-degree turn round its end, back on its starboard side, a turn onto line i + 1.
    pub fn all(lines: usize) -> Vec<Pass> {
        Pass::sweep(&(0..lines).collect::<Vec<_>>(), true, true)
    }

    /// Both sides of each of `lines` (ascending), swept across the farm: to starboard
    /// (`ascending`, each line's port side first) or to port (its starboard side first), so
    /// every turn is towards the next line; the first side of every line runs along the heading
    /// when `forward` (the second comes back, so each line starts at the same end).
    pub fn sweep(lines: &[usize], ascending: bool, forward: bool) -> Vec<Pass> {
        let line_passes = |line: usize| {
            [
                Pass {
                    line,
                    starboard: !ascending,
                    forward,
                },
                Pass {
                    line,
                    starboard: ascending,
                    forward: !forward,
                },
            ]
        };
        if ascending {
            lines.iter().flat_map(|&l| line_passes(l)).collect()
        } else {
            lines.iter().rev().flat_map(|&l| line_passes(l)).collect()
        }
    }

    /// The side of the vehicle the rope is on during this pass.
    pub fn rope_side(&self) -> Side {
        if self.starboard == self.forward {
            Side::Port
        } else {
            Side::Starboard
        }
    }

    /// The side of the line (looking along the farm heading) the vehicle is on.
    pub fn line_side(&self) -> Side {
        if self.starboard {
            Side::Starboard
        } else {
            Side::Port
        }
    }
}

pub(super) fn phase_point(name: &str) -> PlanPoint {
    PlanPoint::Phase {
        name: name.to_string(),
    }
}

pub(super) fn dist(pose: &PoseEstimate, p: [f64; 2]) -> f64 {
    (p[0] - pose.north_m).hypot(p[1] - pose.east_m)
}

pub(super) fn unit(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let (dn, de) = (b[0] - a[0], b[1] - a[1]);
    let l = dn.hypot(de).max(1e-9);
    [dn / l, de / l]
}

/// Where to surface for the fix before the circuit: on the line of the circuit's first leg, at
/// least `run_m` before its first corner (the vehicle runs along the leg at the surface while it
/// fixes, and dives by the corner), and at least `leg_m` from home, so the fix shows how far the
/// dead reckoning drifted on the way.
pub(super) fn farm_fix_point(
    home: [f64; 2],
    corners: &[[f64; 2]],
    leg_m: f64,
    run_m: f64,
) -> [f64; 2] {
    let Some(&first) = corners.first() else {
        return home;
    };
    let back = match corners.get(1) {
        Some(&next) => unit(next, first),
        None => return first,
    };
    protocol::farm_layout::fix_before_corner(home, first, back, leg_m, run_m)
}

/// The circuit round the prior farm at `margin_m`, starting at the corner before line 0's start.
pub(super) fn survey_corners(plan: &LocalInspection, margin_m: f64) -> Vec<[f64; 2]> {
    farm_circuit(
        [plan.center.north_m, plan.center.east_m],
        plan.heading_rad,
        plan.lines.len(),
        plan.spacing_m,
        plan.line_length_m,
        margin_m,
    )
}
