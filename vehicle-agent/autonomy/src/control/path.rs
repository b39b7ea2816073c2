//! Flyable paths: straight lines joined by circular arcs no tighter than the vehicle's minimum
//! turn radius, including the 180-degree turn at a line's end onto the next line (a wider
//! "bulb" turn when the lines are closer than two turn radii). Pure geometry: no vehicle state.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use hardware::pose::wrap_angle;

/// A U-turn is recognised when the two corners are each within this of 90 deg (rad).
const U_TURN_CORNER_TOLERANCE_RAD: f64 = 30.0 * PI / 180.0;
/// ... and the lines before and after are antiparallel within this (rad).
const U_TURN_ANTIPARALLEL_TOLERANCE_RAD: f64 = 20.0 * PI / 180.0;
/// Waypoints closer than this are one waypoint, m.
const DUPLICATE_WAYPOINT_M: f64 = 1e-6;

/// Why a path could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    #[error("a path needs at least 2 distinct waypoints, got {0}")]
    TooFewWaypoints(usize),
    #[error("waypoint {index} is not finite: ({n}, {e})")]
    NonFiniteWaypoint { index: usize, n: f64, e: f64 },
    #[error("minimum turn radius must be positive and finite, got {0} m")]
    BadTurnRadius(f64),
    #[error("line spacing must be finite and non-negative, got {0} m")]
    BadSpacing(f64),
}

/// One piece of a path in the local (north, east) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// A straight line from `start` along `heading_rad` for `length_m`.
    Line {
        start: (f64, f64),
        heading_rad: f64,
        length_m: f64,
    },
    /// A circular arc: points `center + radius (cos a, sin a)` in (north, east) for `a` from
    /// `start_angle_rad` through `sweep_rad` (positive sweeps turn to starboard).
    Arc {
        center: (f64, f64),
        radius_m: f64,
        start_angle_rad: f64,
        sweep_rad: f64,
    },
}

/// The closest point of a segment to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Closest {
    s_m: f64,
    distance_m: f64,
    cross_track_m: f64,
    heading_rad: f64,
}

impl Segment {
    /// Length along the segment, m.
    pub fn length_m(&self) -> f64 {
        match *self {
            Segment::Line { length_m, .. } => length_m,
            Segment::Arc {
                radius_m,
                sweep_rad,
                ..
            } => radius_m * sweep_rad.abs(),
        }
    }

    /// (north, east, heading) at distance `s_m` from the segment's start (clamped to it).
    pub fn point_at(&self, s_m: f64) -> (f64, f64, f64) {
        let s = s_m.clamp(0.0, self.length_m());
        match *self {
            Segment::Line {
                start, heading_rad, ..
            } => {
                let (sn, cs) = heading_rad.sin_cos();
                (start.0 + s * cs, start.1 + s * sn, wrap_angle(heading_rad))
            }
            Segment::Arc {
                center,
                radius_m,
                start_angle_rad,
                sweep_rad,
            } => {
                let a = start_angle_rad + sweep_rad.signum() * s / radius_m;
                let heading = a + sweep_rad.signum() * FRAC_PI_2;
                (
                    center.0 + radius_m * a.cos(),
                    center.1 + radius_m * a.sin(),
                    wrap_angle(heading),
                )
            }
        }
    }

    /// Closest point with `s` restricted to `[s_lo, s_hi]` (segment-local).
    fn closest_in(&self, n: f64, e: f64, s_lo: f64, s_hi: f64) -> Closest {
        let s = match *self {
            Segment::Line {
                start, heading_rad, ..
            } => {
                let (sn, cs) = heading_rad.sin_cos();
                ((n - start.0) * cs + (e - start.1) * sn).clamp(s_lo, s_hi)
            }
            Segment::Arc {
                center,
                radius_m,
                start_angle_rad,
                sweep_rad,
            } => {
                let a = (e - center.1).atan2(n - center.0);
                let delta = if sweep_rad >= 0.0 {
                    (a - start_angle_rad).rem_euclid(TAU)
                } else {
                    (start_angle_rad - a).rem_euclid(TAU)
                };
                let s_free = delta * radius_m;
                if s_free >= s_lo && s_free <= s_hi {
                    s_free
                } else {
                    let d_lo = dist2(self.point_at(s_lo), n, e);
                    let d_hi = dist2(self.point_at(s_hi), n, e);
                    if d_lo <= d_hi {
                        s_lo
                    } else {
                        s_hi
                    }
                }
            }
        };
        let (pn, pe, heading) = self.point_at(s);
        let (sh, ch) = heading.sin_cos();
        // Positive cross-track: the query point lies to starboard of the path.
        let cross_track = -(n - pn) * sh + (e - pe) * ch;
        Closest {
            s_m: s,
            distance_m: dist2((pn, pe, heading), n, e).sqrt(),
            cross_track_m: cross_track,
            heading_rad: heading,
        }
    }

    /// Mirror about the local lateral axis (swaps starboard and port) in a frame where the
    /// segment was built from the origin heading north.
    fn mirrored(&self) -> Segment {
        match *self {
            Segment::Line {
                start,
                heading_rad,
                length_m,
            } => Segment::Line {
                start: (start.0, -start.1),
                heading_rad: -heading_rad,
                length_m,
            },
            Segment::Arc {
                center,
                radius_m,
                start_angle_rad,
                sweep_rad,
            } => Segment::Arc {
                center: (center.0, -center.1),
                radius_m,
                start_angle_rad: -start_angle_rad,
                sweep_rad: -sweep_rad,
            },
        }
    }

    /// Rotate by `heading_rad` about the origin, then translate by `origin`.
    fn placed(&self, origin: (f64, f64), heading_rad: f64) -> Segment {
        let (s, c) = heading_rad.sin_cos();
        let tf = |p: (f64, f64)| (origin.0 + p.0 * c - p.1 * s, origin.1 + p.0 * s + p.1 * c);
        match *self {
            Segment::Line {
                start,
                heading_rad: h,
                length_m,
            } => Segment::Line {
                start: tf(start),
                heading_rad: wrap_angle(h + heading_rad),
                length_m,
            },
            Segment::Arc {
                center,
                radius_m,
                start_angle_rad,
                sweep_rad,
            } => Segment::Arc {
                center: tf(center),
                radius_m,
                start_angle_rad: wrap_angle(start_angle_rad + heading_rad),
                sweep_rad,
            },
        }
    }
}

fn dist2(p: (f64, f64, f64), n: f64, e: f64) -> f64 {
    (p.0 - n).powi(2) + (p.1 - e).powi(2)
}

/// Where a point is relative to a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Distance along the path of the closest point, m.
    pub s_m: f64,
    /// Signed distance from the path, positive to starboard of it, m.
    pub cross_track_m: f64,
    /// The path's heading at the closest point, rad.
    pub path_heading_rad: f64,
}

/// A continuous chain of lines and arcs, parameterised by arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    segments: Vec<Segment>,
    /// Arc length at the start of each segment.
    starts_m: Vec<f64>,
    length_m: f64,
}

impl Path {
    /// A path of the given segments, taken to be continuous (zero-length pieces are dropped).
    pub fn from_segments(segments: Vec<Segment>) -> Path {
        let segments: Vec<Segment> = segments
            .into_iter()
            .filter(|s| s.length_m() > 1e-9)
            .collect();
        let mut starts_m = Vec::with_capacity(segments.len());
        let mut s = 0.0;
        for seg in &segments {
            starts_m.push(s);
            s += seg.length_m();
        }
        Path {
            segments,
            starts_m,
            length_m: s,
        }
    }

    /// The pieces of the path in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Total length, m.
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// (north, east, heading) at arc length `s_m`, clamped to the path.
    pub fn point_at(&self, s_m: f64) -> (f64, f64, f64) {
        let Some(last) = self.segments.last() else {
            return (0.0, 0.0, 0.0);
        };
        let s = s_m.clamp(0.0, self.length_m);
        let i = self
            .starts_m
            .partition_point(|&s0| s0 <= s)
            .saturating_sub(1);
        match self.segments.get(i) {
            Some(seg) => seg.point_at(s - self.starts_m[i]),
            None => last.point_at(last.length_m()),
        }
    }

    /// Signed curvature at arc length `s_m`, 1/m: positive where the path turns to starboard,
    /// 0 on lines. Speed times curvature is the yaw rate that keeps a vehicle on an arc.
    pub fn curvature_at(&self, s_m: f64) -> f64 {
        if self.segments.is_empty() || !s_m.is_finite() {
            return 0.0;
        }
        let s = s_m.clamp(0.0, self.length_m);
        let i = self
            .starts_m
            .partition_point(|&s0| s0 <= s)
            .saturating_sub(1);
        match self.segments.get(i) {
            Some(Segment::Arc {
                radius_m,
                sweep_rad,
                ..
            }) if *radius_m > 0.0 => sweep_rad.signum() / radius_m,
            _ => 0.0,
        }
    }

    /// Closest point of the whole path: `(s_m, cross_track_m, path_heading_rad)`.
    pub fn closest(&self, n: f64, e: f64) -> (f64, f64, f64) {
        let p = self.closest_between(n, e, 0.0, self.length_m);
        (p.s_m, p.cross_track_m, p.path_heading_rad)
    }

    /// Closest point with arc length restricted to `[s_from_m, s_to_m]`: a follower uses it
    /// to keep progressing where a path passes near itself (the loop of a bulb turn).
    pub fn closest_between(&self, n: f64, e: f64, s_from_m: f64, s_to_m: f64) -> PathPoint {
        let mut best: Option<(f64, Closest)> = None;
        for (seg, &s0) in self.segments.iter().zip(&self.starts_m) {
            let len = seg.length_m();
            let lo = (s_from_m - s0).max(0.0);
            let hi = (s_to_m - s0).min(len);
            if lo > hi {
                continue;
            }
            let c = seg.closest_in(n, e, lo, hi);
            if best
                .as_ref()
                .is_none_or(|(_, b)| c.distance_m < b.distance_m)
            {
                best = Some((s0, c));
            }
        }
        match best {
            Some((s0, c)) => PathPoint {
                s_m: s0 + c.s_m,
                cross_track_m: c.cross_track_m,
                path_heading_rad: c.heading_rad,
            },
            None => PathPoint {
                s_m: 0.0,
                cross_track_m: 0.0,
                path_heading_rad: 0.0,
            },
        }
    }

    /// The tightest arc radius on the path (infinite for straight paths), m.
    pub fn min_radius_m(&self) -> f64 {
        self.segments
            .iter()
            .filter_map(|s| match s {
                Segment::Arc { radius_m, .. } => Some(*radius_m),
                Segment::Line { .. } => None,
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// The 180-degree turn from the end of a line onto the next, parallel line `spacing_m` to
/// starboard (`turn_right`) or port, ending level with where it started, heading back.
///
/// With `spacing_m >= 2 r` it is a quarter circle, a straight across and a quarter circle. With
/// closer lines it is a bulb turn (three arcs of radius `r`: away from the next line, round,
/// and back), so the vehicle never turns tighter than `r`.
pub fn line_turn(
    end_n: f64,
    end_e: f64,
    heading_rad: f64,
    spacing_m: f64,
    turn_right: bool,
    min_turn_radius_m: f64,
) -> Result<Path, PathError> {
    check_radius(min_turn_radius_m)?;
    if !spacing_m.is_finite() || spacing_m < 0.0 {
        return Err(PathError::BadSpacing(spacing_m));
    }
    if !(end_n.is_finite() && end_e.is_finite() && heading_rad.is_finite()) {
        return Err(PathError::NonFiniteWaypoint {
            index: 0,
            n: end_n,
            e: end_e,
        });
    }
    let segs = line_turn_segments(
        (end_n, end_e),
        heading_rad,
        spacing_m,
        turn_right,
        min_turn_radius_m,
    );
    Ok(Path::from_segments(segs))
}

fn check_radius(r: f64) -> Result<(), PathError> {
    if r.is_finite() && r > 0.0 {
        Ok(())
    } else {
        Err(PathError::BadTurnRadius(r))
    }
}

/// Segments of [`line_turn`]; built for a starboard turn in a frame at the origin heading north
/// (x forward, y to starboard), then mirrored and placed.
fn line_turn_segments(
    start: (f64, f64),
    heading_rad: f64,
    s: f64,
    turn_right: bool,
    r: f64,
) -> Vec<Segment> {
    let local: Vec<Segment> = if s >= 2.0 * r {
        vec![
            Segment::Arc {
                center: (0.0, r),
                radius_m: r,
                start_angle_rad: -FRAC_PI_2,
                sweep_rad: FRAC_PI_2,
            },
            Segment::Line {
                start: (r, r),
                heading_rad: FRAC_PI_2,
                length_m: s - 2.0 * r,
            },
            Segment::Arc {
                center: (0.0, s - r),
                radius_m: r,
                start_angle_rad: 0.0,
                sweep_rad: FRAC_PI_2,
            },
        ]
    } else {
        // Bulb: C1 = (0, -r) turning to port, C2 on the symmetry line y = s/2 touching C1 and
        // C3 = (0, s + r), then C3 turning to port onto the new line.
        let half = 0.5 * s + r;
        let x2 = (4.0 * r * r - half * half).max(0.0).sqrt();
        let c1 = (0.0, -r);
        let c2 = (x2, 0.5 * s);
        let c3 = (0.0, s + r);
        let m1 = (0.5 * (c1.0 + c2.0), 0.5 * (c1.1 + c2.1));
        let m2 = (0.5 * (c2.0 + c3.0), 0.5 * (c2.1 + c3.1));
        let ang = |p: (f64, f64), c: (f64, f64)| (p.1 - c.1).atan2(p.0 - c.0);
        let a1_end = ang(m1, c1);
        let a2_start = ang(m1, c2);
        let a2_end = ang(m2, c2);
        let a3_start = ang(m2, c3);
        vec![
            Segment::Arc {
                center: c1,
                radius_m: r,
                start_angle_rad: FRAC_PI_2,
                sweep_rad: a1_end - FRAC_PI_2,
            },
            Segment::Arc {
                center: c2,
                radius_m: r,
                start_angle_rad: a2_start,
                sweep_rad: (a2_end - a2_start).rem_euclid(TAU),
            },
            Segment::Arc {
                center: c3,
                radius_m: r,
                start_angle_rad: a3_start,
                sweep_rad: -FRAC_PI_2 - a3_start,
            },
        ]
    };
    local
        .into_iter()
        .map(|seg| if turn_right { seg } else { seg.mirrored() })
        .map(|seg| seg.placed(start, heading_rad))
        .collect()
}

/// A starboard-or-port arc from `p` (heading `heading_rad`) until the vehicle points at
/// `target`, then the straight to it. Used where a corner is too sharp for a fillet.
fn arc_then_tangent(p: (f64, f64), heading_rad: f64, target: (f64, f64), r: f64) -> Vec<Segment> {
    let (sh, ch) = heading_rad.sin_cos();
    let rel = (target.0 - p.0, target.1 - p.1);
    let mut right = -rel.0 * sh + rel.1 * ch >= 0.0;
    for _ in 0..2 {
        let sign = if right { 1.0 } else { -1.0 };
        // Starboard normal is (-sin, cos).
        let c = (p.0 - sign * r * sh, p.1 + sign * r * ch);
        let v = (target.0 - c.0, target.1 - c.1);
        let d = v.0.hypot(v.1);
        if d <= r * (1.0 + 1e-9) {
            right = !right;
            continue;
        }
        let gamma = v.1.atan2(v.0);
        let alpha = (r / d).acos();
        let phi = gamma - sign * alpha;
        let phi0 = (p.1 - c.1).atan2(p.0 - c.0);
        let sweep = if right {
            (phi - phi0).rem_euclid(TAU)
        } else {
            -(phi0 - phi).rem_euclid(TAU)
        };
        let q = (c.0 + r * phi.cos(), c.1 + r * phi.sin());
        let line_heading = phi + sign * FRAC_PI_2;
        return vec![
            Segment::Arc {
                center: c,
                radius_m: r,
                start_angle_rad: phi0,
                sweep_rad: sweep,
            },
            Segment::Line {
                start: q,
                heading_rad: wrap_angle(line_heading),
                length_m: (target.0 - q.0).hypot(target.1 - q.1),
            },
        ];
    }
    // Unreachable for distinct points, but stay total: go straight.
    vec![line_between(p, target)]
}

fn line_between(a: (f64, f64), b: (f64, f64)) -> Segment {
    Segment::Line {
        start: a,
        heading_rad: (b.1 - a.1).atan2(b.0 - a.0),
        length_m: (b.0 - a.0).hypot(b.1 - a.1),
    }
}

fn heading_between(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.1 - a.1).atan2(b.0 - a.0)
}

/// A flyable path through `waypoints` (north, east): corners are rounded with arcs of
/// `min_turn_radius_m`; a pair of right-angle corners that reverses direction (the end of a
/// survey line) becomes a [`line_turn`]; a corner too sharp for its neighbouring legs is flown
/// as a turn past the waypoint onto a straight to the next one.
pub fn smooth_path(waypoints: &[(f64, f64)], min_turn_radius_m: f64) -> Result<Path, PathError> {
    check_radius(min_turn_radius_m)?;
    let r = min_turn_radius_m;
    for (index, &(n, e)) in waypoints.iter().enumerate() {
        if !(n.is_finite() && e.is_finite()) {
            return Err(PathError::NonFiniteWaypoint { index, n, e });
        }
    }
    let mut w: Vec<(f64, f64)> = Vec::with_capacity(waypoints.len());
    for &p in waypoints {
        if w.last()
            .is_none_or(|&q: &(f64, f64)| (p.0 - q.0).hypot(p.1 - q.1) > DUPLICATE_WAYPOINT_M)
        {
            w.push(p);
        }
    }
    if w.len() < 2 {
        return Err(PathError::TooFewWaypoints(w.len()));
    }
    let last = w.len() - 1;
    let mut segs: Vec<Segment> = Vec::new();
    let mut cur = w[0];
    let mut cur_heading = heading_between(w[0], w[1]);
    let mut i = 1;
    while i < last {
        let h_in = if (w[i].0 - cur.0).hypot(w[i].1 - cur.1) > DUPLICATE_WAYPOINT_M {
            heading_between(cur, w[i])
        } else {
            cur_heading
        };
        let h_mid = heading_between(w[i], w[i + 1]);
        let d1 = wrap_angle(h_mid - h_in);
        if i + 1 < last {
            let h_out = heading_between(w[i + 1], w[i + 2]);
            let d2 = wrap_angle(h_out - h_mid);
            let right_angle = |d: f64| (d.abs() - FRAC_PI_2).abs() < U_TURN_CORNER_TOLERANCE_RAD;
            let reversing =
                (wrap_angle(h_out - h_in).abs() - PI).abs() < U_TURN_ANTIPARALLEL_TOLERANCE_RAD;
            if right_angle(d1) && right_angle(d2) && d1.signum() == d2.signum() && reversing {
                let (sh, ch) = h_in.sin_cos();
                let rel = (w[i + 1].0 - w[i].0, w[i + 1].1 - w[i].1);
                let along = rel.0 * ch + rel.1 * sh;
                let spacing = (-rel.0 * sh + rel.1 * ch).abs();
                let start = (w[i].0 + along.max(0.0) * ch, w[i].1 + along.max(0.0) * sh);
                segs.push(line_between(cur, start));
                let turn = line_turn_segments(start, h_in, spacing, d1 > 0.0, r);
                if let Some(end) = turn.last() {
                    let (n, e, h) = end.point_at(end.length_m());
                    cur = (n, e);
                    cur_heading = h;
                }
                segs.extend(turn);
                i += 2;
                continue;
            }
        }
        if d1.abs() < 1e-9 {
            i += 1;
            continue;
        }
        let tangent = r * (0.5 * d1.abs()).tan();
        let avail_in = (w[i].0 - cur.0).hypot(w[i].1 - cur.1);
        let out_len = (w[i + 1].0 - w[i].0).hypot(w[i + 1].1 - w[i].1);
        let avail_out = if i + 1 == last {
            out_len
        } else {
            0.5 * out_len
        };
        if tangent.is_finite() && tangent <= avail_in && tangent <= avail_out {
            let (si, ci) = h_in.sin_cos();
            let (so, co) = h_mid.sin_cos();
            let t_in = (w[i].0 - tangent * ci, w[i].1 - tangent * si);
            let t_out = (w[i].0 + tangent * co, w[i].1 + tangent * so);
            segs.push(line_between(cur, t_in));
            let sign = d1.signum();
            let center = (t_in.0 - sign * r * si, t_in.1 + sign * r * ci);
            let a0 = (t_in.1 - center.1).atan2(t_in.0 - center.0);
            segs.push(Segment::Arc {
                center,
                radius_m: r,
                start_angle_rad: a0,
                sweep_rad: d1,
            });
            cur = t_out;
            cur_heading = h_mid;
        } else {
            segs.push(line_between(cur, w[i]));
            let turn = arc_then_tangent(w[i], h_in, w[i + 1], r);
            if let Some(Segment::Line { heading_rad, .. }) = turn.last() {
                cur_heading = *heading_rad;
            }
            segs.extend(turn);
            cur = w[i + 1];
            // w[i + 1] is reached; the next corner starts there.
        }
        i += 1;
    }
    segs.push(line_between(cur, w[last]));
    Ok(Path::from_segments(segs))
}
