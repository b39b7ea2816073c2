//! What returns sound in one ping of one side, from the geometry alone: where each rope crosses
//! the beam plane (with the kelp curtain below it and its shadow on the seabed), the buoys and
//! the anchors in the beam's footprint. Only the farm's items near the beam line are visited
//! (through the farm's spatial index), so a ping costs the same on a small farm and a large one.
//!
//! Reads the true farm (it is part of the simulated world), never any autonomy state; levels are
//! each intensity model's business.

use super::PingGeometry;
use crate::spatial::Item;

/// The kelp curtain hanging below a rope where it crosses the beam.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curtain {
    /// Slant ranges of the curtain's nearest and farthest parts, m.
    pub near_m: f64,
    pub far_m: f64,
    /// Kelp cover there, 0-1.
    pub kelp: f64,
    /// sin(depression) of the curtain's middle.
    pub sin_depression_mid: f64,
    /// Slant ranges of the seabed whose rays pass through the curtain, m.
    pub shadow_m: Option<(f64, f64)>,
    /// Fraction of the seabed return dense kelp takes away.
    pub shadow_fraction: f64,
}

/// One thing in the beam.
#[derive(Debug, Clone, PartialEq)]
pub enum Echo {
    /// A rope crossing the beam plane.
    Rope {
        line: usize,
        range_m: f64,
        sin_depression: f64,
        curtain: Option<Curtain>,
    },
    /// A surface buoy: its return spans its diameter.
    Buoy {
        id: usize,
        from_m: f64,
        to_m: f64,
        sin_depression: f64,
    },
    /// An anchor block on the seabed and the shadow it casts.
    Anchor {
        line: usize,
        range_m: f64,
        half_m: f64,
        sin_depression: f64,
        shadow_to_m: f64,
    },
}

/// Fixed sizes of the farm's hardware the sonar sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hardware {
    /// Along-track half-width of the beam footprint per metre of range.
    pub along_track_half_angle_rad: f64,
    /// Anchor block size, m.
    pub anchor_size_m: f64,
    /// Fraction of the seabed return lost behind dense kelp.
    pub kelp_shadow: f64,
    /// Whether kelp curtains are looked for at all (a model without kelp skips them).
    pub kelp: bool,
}

/// The echoes of one side's ping into `out` (cleared first), in the farm's order: ropes by line
/// and along each rope, then buoys, then anchors. `along` and `across` are the horizontal unit
/// vectors along track and toward this side; `keys` is scratch.
pub fn collect(
    g: &PingGeometry<'_>,
    along: (f64, f64),
    across: (f64, f64),
    range_m: f64,
    hw: &Hardware,
    keys: &mut Vec<u64>,
    out: &mut Vec<Echo>,
) {
    keys.clear();
    let farm = g.farm;
    // Everything that can return lies within this of the beam line (buoys and anchors by their
    // footprint, rope crossings on it).
    let reach_m = (farm.buoy_radius_m.max(0.5 * hw.anchor_size_m)
        + range_m * hw.along_track_half_angle_rad.abs())
        + 0.1;
    let far = (
        g.north_m + across.0 * range_m,
        g.east_m + across.1 * range_m,
    );
    farm.index()
        .near_segment((g.north_m, g.east_m), far, reach_m, keys);
    keys.sort_unstable();
    keys.dedup();
    collect_keys(g, along, across, range_m, hw, keys, out);
}

/// The echoes of the items `keys` names (sorted, unique) into `out` (cleared first).
fn collect_keys(
    g: &PingGeometry<'_>,
    along: (f64, f64),
    across: (f64, f64),
    range_m: f64,
    hw: &Hardware,
    keys: &[u64],
    out: &mut Vec<Echo>,
) {
    out.clear();
    let z = g.depth_m;
    let farm = g.farm;
    let rel = |n: f64, e: f64| {
        let (dn, de) = (n - g.north_m, e - g.east_m);
        (dn * along.0 + de * along.1, dn * across.0 + de * across.1)
    };
    for key in keys {
        match Item::from_key(*key) {
            Item::Segment { rope, segment } => {
                let Some(rope) = farm.ropes.get(rope) else {
                    continue;
                };
                let Some(w) = rope.points.get(segment..segment + 2) else {
                    continue;
                };
                let (a0, y0) = rel(w[0].north_m, w[0].east_m);
                let (a1, y1) = rel(w[1].north_m, w[1].east_m);
                if (a0 > 0.0 && a1 > 0.0) || (a0 < 0.0 && a1 < 0.0) || a0 == a1 {
                    continue;
                }
                if let Some(s_break) = rope.break_along_m {
                    if w[0].along_m <= s_break && s_break <= w[1].along_m {
                        continue;
                    }
                }
                let t = a0 / (a0 - a1);
                let y = y0 + t * (y1 - y0);
                if y <= 0.0 {
                    continue;
                }
                let depth = w[0].depth_m + t * (w[1].depth_m - w[0].depth_m);
                let kelp = w[0].kelp as f64 + t * (w[1].kelp as f64 - w[0].kelp as f64);
                let dz = depth - z;
                let r = y.hypot(dz);
                if r >= range_m {
                    continue;
                }
                let curtain = if kelp > 0.0 && hw.kelp {
                    curtain(g, y, depth, kelp, range_m, hw)
                } else {
                    None
                };
                out.push(Echo::Rope {
                    line: rope.line,
                    range_m: r,
                    sin_depression: dz / r,
                    curtain,
                });
            }
            Item::Buoy(i) => {
                let Some(buoy) = farm.buoys.get(i).filter(|b| b.present) else {
                    continue;
                };
                let radius = farm.buoy_radius_m;
                let (a, y) = rel(buoy.north_m, buoy.east_m);
                if y <= 0.0 || y > range_m {
                    continue;
                }
                let half_footprint = radius + y * hw.along_track_half_angle_rad;
                if a.abs() >= half_footprint {
                    continue;
                }
                let chord = (radius * radius - (a.abs().min(radius)).powi(2))
                    .sqrt()
                    .max(0.3 * radius);
                let r = y.hypot(z) - chord;
                if r <= 0.0 || r >= range_m {
                    continue;
                }
                out.push(Echo::Buoy {
                    id: buoy.id,
                    from_m: r,
                    to_m: r + 2.0 * chord,
                    sin_depression: -z / y.hypot(z),
                });
            }
            Item::Anchor(i) => {
                let Some(anchor) = farm.anchors.get(i) else {
                    continue;
                };
                let (a, y) = rel(anchor.north_m, anchor.east_m);
                let half = 0.5 * hw.anchor_size_m;
                if y <= 0.0 || a.abs() > half + y * hw.along_track_half_angle_rad {
                    continue;
                }
                let alt = anchor.depth_m - z;
                let r = y.hypot(alt);
                if r >= range_m || alt <= hw.anchor_size_m {
                    continue;
                }
                // Shadow: the block hides the seabed out to where its top's ray meets the ground.
                let ground_end = (y + half) * alt / (alt - hw.anchor_size_m);
                out.push(Echo::Anchor {
                    line: anchor.line,
                    range_m: r,
                    half_m: half,
                    sin_depression: alt / r,
                    shadow_to_m: ground_end.hypot(alt),
                });
            }
        }
    }
}

/// The kelp curtain below a rope crossing `y` m out at `depth`, if it has any height.
fn curtain(
    g: &PingGeometry<'_>,
    y: f64,
    depth: f64,
    kelp: f64,
    range_m: f64,
    hw: &Hardware,
) -> Option<Curtain> {
    let z = g.depth_m;
    let top = depth + 0.1;
    let bottom = (depth + g.farm.kelp_length_m).min(g.seabed_depth_m);
    if bottom <= top {
        return None;
    }
    let near = if z >= top && z <= bottom {
        y
    } else {
        y.hypot(top - z).min(y.hypot(bottom - z))
    };
    let far = y.hypot(top - z).max(y.hypot(bottom - z));
    let mid_dz = 0.5 * (top + bottom) - z;
    // Rays to the seabed that pass through the curtain lose part of their energy.
    let alt = g.seabed_depth_m - z;
    let mut shadow_m = None;
    if alt > 0.0 && bottom > z {
        // Ground distances whose rays cross the curtain between top and bottom.
        let y_far = if top > z {
            y * alt / (top - z)
        } else {
            f64::INFINITY
        };
        let y_near = y * alt / (bottom - z).max(1e-6);
        let (from_y, to_y) = (y_near.max(y), y_far);
        if to_y > from_y {
            let from_r = from_y.hypot(alt);
            let to_r = if to_y.is_finite() {
                to_y.hypot(alt)
            } else {
                range_m
            };
            shadow_m = Some((from_r, to_r));
        }
    }
    Some(Curtain {
        near_m: near,
        far_m: far,
        kelp,
        sin_depression_mid: mid_dz / y.hypot(mid_dz),
        shadow_m,
        shadow_fraction: hw.kelp_shadow,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::Environment;
    use crate::farm::Farm;
    use crate::scenario::Scenario;
    use crate::spatial::Item;
    use rand::{Rng, SeedableRng};

    /// Every item of the farm, as the index names them.
    fn every_key(farm: &Farm) -> Vec<u64> {
        let mut keys = Vec::new();
        for (r, rope) in farm.ropes.iter().enumerate() {
            for s in 0..rope.points.len().saturating_sub(1) {
                keys.push(
                    Item::Segment {
                        rope: r,
                        segment: s,
                    }
                    .key(),
                );
            }
        }
        keys.extend((0..farm.buoys.len()).map(|i| Item::Buoy(i).key()));
        keys.extend((0..farm.anchors.len()).map(|i| Item::Anchor(i).key()));
        keys.sort_unstable();
        keys
    }

    #[test]
    fn the_index_gives_exactly_the_echoes_of_visiting_everything() {
        let s = Scenario::builtin("commercial").unwrap();
        let env = Environment::new(&s.environment, s.farm.center_n_m, s.farm.center_e_m);
        let mut farm = Farm::new(&s.farm, &env, &s.prior.missing_buoys, 3);
        farm.drift_buoy(5, 1.5, -2.0);
        farm.break_rope(2, 0.4, &env);
        let all = every_key(&farm);
        let hw = Hardware {
            along_track_half_angle_rad: 0.5f64.to_radians(),
            anchor_size_m: 0.5,
            kelp_shadow: 0.3,
            kelp: true,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut keys, mut fast, mut slow) = (Vec::new(), Vec::new(), Vec::new());
        let mut seen = 0;
        for _ in 0..3000 {
            let heading: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let g = PingGeometry {
                north_m: s.farm.center_n_m + rng.random_range(-130.0..130.0),
                east_m: s.farm.center_e_m + rng.random_range(-130.0..130.0),
                depth_m: rng.random_range(0.0..6.0),
                heading_rad: heading,
                seabed_depth_m: 20.0,
                seabed_gradient: (0.0, 0.0),
                rpm: 600.0,
                farm: &farm,
            };
            let (sh, ch) = heading.sin_cos();
            for sign in [-1.0, 1.0] {
                let across = (-sh * sign, ch * sign);
                collect(&g, (ch, sh), across, 40.0, &hw, &mut keys, &mut fast);
                collect_keys(&g, (ch, sh), across, 40.0, &hw, &all, &mut slow);
                assert_eq!(fast, slow);
                seen += fast.len();
            }
        }
        assert!(seen > 1000, "the test pings saw only {seen} echoes");
    }
}
