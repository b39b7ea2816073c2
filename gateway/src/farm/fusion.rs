//! One map of a farm from every vehicle's map of it: a buoy seen by two vehicles becomes one buoy
//! whose estimate combines both, and each fused estimate says which vehicles and how many
//! detections it came from. Pure: no store, no clock; the caller picks which maps make a visit.
//!
//! Vehicles' estimates are taken as independent of each other (each has its own navigation error
//! and its own detections), so a matched pair is fused in information form. Estimates within one
//! vehicle's map are never merged with each other: that vehicle's clustering already decided they
//! are different buoys. Each vehicle's map is first moved onto the others' by the offset most of
//! its buoys agree on (their navigation errors differ by metres) and turned by what those buoys
//! then say (each vehicle's compass has its own bias, which turns its whole map about where it
//! dived), then laid again onto all the others as placed; the shifts and turns average to zero.

use nalgebra::{Matrix2, Vector2};
use protocol::geo::LocalFrame;
use protocol::{BuoyEstimate, FarmMap, LineEstimate, MapPoint};
use serde::{Deserialize, Serialize};

use super::plane::{turn_between, turned, NearIndex};

/// Squared Mahalanobis distance under which two vehicles' buoys are taken as one: the 99.9 % point
/// of the chi-squared distribution with two degrees of freedom.
pub const BUOY_GATE_CHI2: f64 = 13.82;

/// One vehicle's navigation error relative to another's (m, one sigma a vehicle), which a buoy's
/// covariance does not carry (it is the spread of that vehicle's detections in its own frame).
/// Added to the gate only, so two vehicles' views of one buoy are matched despite their offset;
/// it does not enter the fused estimate. An assumed figure, to be measured on fleet runs.
pub const RELATIVE_NAV_STD_M: f64 = 0.5;

/// Two vehicles' maps are searched for a common offset up to this far apart, m: two standalone
/// receivers' errors (about 2 m each, 4 at worst) apart, and less than a farm's line spacing
/// (8-10 m), so a shift by a whole line is never tried.
pub const MAX_RELATIVE_OFFSET_M: f64 = 6.0;

/// A buoy of one map this close to one of another, once offset, counts for their offset, m.
const OFFSET_INLIER_M: f64 = 1.0;

/// A map is moved only when this many of its buoys agree on the offset.
const MIN_OFFSET_INLIERS: usize = 3;

/// A map is turned only when this many of its buoys, once moved, lie near another map's, and by
/// at most [`MAX_RELATIVE_TURN_DEG`]: fewer, or all near one spot, do not fix a turn.
const MIN_TURN_PAIRS: usize = 8;

/// Two vehicles' maps are turned from each other by at most this, degrees: each compass's
/// residual deviation is about 1.5 degrees (one sigma, the simulator's and a typical figure).
pub const MAX_RELATIVE_TURN_DEG: f64 = 4.0;

/// Times every map is laid again onto all the others as placed ...
const CONSENSUS_ROUNDS: usize = 2;
/// ... searching turns this far either side of its last, degrees.
const CONSENSUS_TURN_DEG: f64 = 2.5;

/// The turns tried between two maps are this far apart, degrees: the far end of a 200 m farm
/// moves 0.4 m between two of them, within [`OFFSET_INLIER_M`].
const TURN_STEP_DEG: f64 = 0.25;

/// Floor on a buoy's position variance (m^2), so a vehicle that reports a near-zero covariance
/// (few detections, or a bug) cannot claim the fused estimate alone or make the gate vanish.
pub const MIN_BUOY_VARIANCE_M2: f64 = 0.01;

/// Lines of two vehicles that share no fused buoy are still one line when their midpoints lie this
/// close across the line (m) and their headings differ by less than [`LINE_HEADING_GATE_DEG`].
pub const LINE_LATERAL_GATE_M: f64 = 2.0;

/// Heading difference (deg, modulo 180) under which two lines may be one.
pub const LINE_HEADING_GATE_DEG: f64 = 10.0;

/// Floor on a line's lateral standard deviation (m), as [`MIN_BUOY_VARIANCE_M2`] for buoys.
pub const MIN_LINE_STD_M: f64 = 0.05;

/// One vehicle's estimate that went into a fused one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Source {
    pub vehicle_id: String,
    /// The estimate's id in that vehicle's map.
    pub id: usize,
    /// Detections behind it (for a line: those of its buoys).
    pub detections: usize,
}

/// A buoy of the fused map, with where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FusedBuoy {
    /// The fused estimate; `count` is the detections of every source together.
    pub estimate: BuoyEstimate,
    pub sources: Vec<Source>,
}

/// A line of the fused map, with where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FusedLine {
    /// The fused estimate; `buoy_ids` index the fused map's buoys.
    pub estimate: LineEstimate,
    pub sources: Vec<Source>,
}

/// How far one vehicle's map was moved before fusion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct MapOffset {
    pub vehicle_id: String,
    /// Added to its buoys and lines (north, east), m, after the turn.
    pub shift_m: [f64; 2],
    /// Its buoys and lines turned about the farm's centre (the frame's origin) by this,
    /// degrees clockwise, before the shift.
    #[serde(default)]
    pub rotation_deg: f64,
    /// Its buoys that agreed on the offset (0: not moved).
    pub matched: usize,
}

/// How one vehicle's map is laid on the others': turned about the frame's origin, then shifted.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Placement {
    angle_rad: f64,
    shift: Vector2<f64>,
    /// Buoys that agreed on the offset.
    matched: usize,
}

impl Placement {
    const NONE: Placement = Placement {
        angle_rad: 0.0,
        shift: Vector2::new(0.0, 0.0),
        matched: 0,
    };

    fn apply(&self, p: Vector2<f64>) -> Vector2<f64> {
        turned(p, self.angle_rad) + self.shift
    }

    /// A covariance in the turned map's axes.
    fn covariance(&self, c: Matrix2<f64>) -> Matrix2<f64> {
        let (s, k) = self.angle_rad.sin_cos();
        let r = Matrix2::new(k, -s, s, k);
        r * c * r.transpose()
    }
}

/// The farm as the fleet mapped it on one visit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FusedFarmMap {
    /// The newest of the maps fused.
    pub time_unix_s: f64,
    /// The vehicles whose maps were fused, sorted.
    pub vehicles: Vec<String>,
    pub buoys: Vec<FusedBuoy>,
    pub lines: Vec<FusedLine>,
    /// Each vehicle's map moved onto the others': their navigation errors differ by metres, and
    /// one buoy would otherwise be two. The shifts average to zero (the fleet's mean position is
    /// kept, better than any one vehicle's).
    #[serde(default)]
    pub offsets: Vec<MapOffset>,
}

impl FusedFarmMap {
    /// Each fused buoy's position (north, east) in `frame`, in the map's order.
    pub fn buoy_positions(&self, frame: &LocalFrame) -> Vec<Vector2<f64>> {
        self.buoys
            .iter()
            .map(|b| {
                let (n, e) = frame.to_local(b.estimate.lat, b.estimate.lon);
                Vector2::new(n, e)
            })
            .collect()
    }
}

/// A buoy being fused: its information (inverse covariance) and information-weighted position.
struct BuoyCluster {
    information: Matrix2<f64>,
    information_position: Vector2<f64>,
    sources: Vec<Source>,
    /// The latest any source saw it.
    last_seen_unix_s: Option<f64>,
}

impl BuoyCluster {
    fn covariance(&self) -> Matrix2<f64> {
        self.information
            .try_inverse()
            .unwrap_or_else(|| Matrix2::identity() * MIN_BUOY_VARIANCE_M2)
    }

    fn position(&self) -> Vector2<f64> {
        self.covariance() * self.information_position
    }

    fn add(
        &mut self,
        position: Vector2<f64>,
        covariance: Matrix2<f64>,
        source: Source,
        last_seen_unix_s: Option<f64>,
    ) {
        self.last_seen_unix_s = match (self.last_seen_unix_s, last_seen_unix_s) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        let information = information_of(covariance);
        self.information += information;
        self.information_position += information * position;
        self.sources.push(source);
    }
}

/// A line being fused: endpoints accumulated with weights 1/σ², oriented like the first source.
struct LineCluster {
    start_weighted: Vector2<f64>,
    end_weighted: Vector2<f64>,
    weight: f64,
    buoys: Vec<usize>,
    sources: Vec<Source>,
}

impl LineCluster {
    fn start(&self) -> Vector2<f64> {
        self.start_weighted / self.weight
    }

    fn end(&self) -> Vector2<f64> {
        self.end_weighted / self.weight
    }
}

/// Fuse the maps of one visit into one, in `frame`'s north/east: of each vehicle only its newest
/// map counts. The result does not depend on the order of `maps` (they are taken in vehicle-id
/// order).
pub fn fuse(maps: &[FarmMap], frame: &LocalFrame) -> FusedFarmMap {
    let mut ordered: Vec<&FarmMap> = maps.iter().collect();
    ordered.sort_by(|a, b| {
        a.vehicle_id
            .cmp(&b.vehicle_id)
            .then(b.time_unix_s.total_cmp(&a.time_unix_s))
    });
    // A vehicle's newer map supersedes its older ones; fusing both would count its detections twice.
    ordered.dedup_by(|later, first| later.vehicle_id == first.vehicle_id);

    let placements = relative_placements(&ordered, frame);
    let mut buoys: Vec<BuoyCluster> = Vec::new();
    // For each map, the fused buoy each of its buoy ids went to.
    let mut buoy_index: Vec<Vec<(usize, usize)>> = Vec::new();
    for (map, placement) in ordered.iter().zip(&placements) {
        buoy_index.push(fuse_buoys_of(map, placement, frame, &mut buoys));
    }

    let mut lines: Vec<LineCluster> = Vec::new();
    for ((map, index), placement) in ordered.iter().zip(&buoy_index).zip(&placements) {
        for line in &map.lines {
            fuse_line(map, line, placement, index, frame, &mut lines);
        }
    }

    let fused_buoys = buoys
        .iter()
        .enumerate()
        .map(|(id, cluster)| fused_buoy(id, cluster, frame))
        .collect();
    let fused_lines = lines
        .iter()
        .enumerate()
        .map(|(id, cluster)| fused_line(id, cluster, frame))
        .collect();
    let vehicles: Vec<String> = ordered.iter().map(|m| m.vehicle_id.clone()).collect();
    FusedFarmMap {
        time_unix_s: ordered
            .iter()
            .map(|m| m.time_unix_s)
            .fold(f64::NEG_INFINITY, f64::max)
            .max(0.0),
        offsets: ordered
            .iter()
            .zip(&placements)
            .map(|(m, p)| MapOffset {
                vehicle_id: m.vehicle_id.clone(),
                shift_m: [p.shift.x, p.shift.y],
                rotation_deg: p.angle_rad.to_degrees(),
                matched: p.matched,
            })
            .collect(),
        vehicles,
        buoys: fused_buoys,
        lines: fused_lines,
    }
}

/// Each map's buoys in `frame`, the unusable left out.
fn buoy_positions(map: &FarmMap, frame: &LocalFrame) -> Vec<Vector2<f64>> {
    map.buoys
        .iter()
        .filter(|b| sane_covariance(b.cov_ne_m2).is_some())
        .map(|b| {
            let (n, e) = frame.to_local(b.lat, b.lon);
            Vector2::new(n, e)
        })
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect()
}

/// How each map is laid onto the one with the most buoys ([`place_onto`]), less the placements' mean, so the fleet's mean position and heading are kept.
fn relative_placements(maps: &[&FarmMap], frame: &LocalFrame) -> Vec<Placement> {
    let positions: Vec<Vec<Vector2<f64>>> = maps.iter().map(|m| buoy_positions(m, frame)).collect();
    let Some(reference) = (0..positions.len())
        .max_by(|&a, &b| positions[a].len().cmp(&positions[b].len()).then(b.cmp(&a)))
    else {
        return Vec::new();
    };
    let mut placements: Vec<Placement> = positions
        .iter()
        .enumerate()
        .map(|(k, p)| {
            if k == reference {
                return Placement {
                    matched: positions[k].len(),
                    ..Placement::NONE
                };
            }
            place_onto(p, &positions[reference])
        })
        .collect();
    placements = centred(placements);
    // Then each map onto all the others as placed: a map that overlaps the reference on one
    // side only is turned by where they overlap, and every map's own stretch shows there.
    for _ in 0..CONSENSUS_ROUNDS {
        let placed: Vec<Vec<Vector2<f64>>> = positions
            .iter()
            .zip(&placements)
            .map(|(p, placement)| p.iter().map(|q| placement.apply(*q)).collect())
            .collect();
        let next = (0..positions.len())
            .map(|k| {
                let others: Vec<Vector2<f64>> = placed
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != k)
                    .flat_map(|(_, p)| p.iter().copied())
                    .collect();
                match place_near(
                    &positions[k],
                    &others,
                    placements[k].angle_rad,
                    CONSENSUS_TURN_DEG,
                ) {
                    p if p.matched > 0 => p,
                    _ => placements[k],
                }
            })
            .collect();
        placements = centred(next);
    }
    placements
}

/// `placements` less their mean turn and shift: the fleet's mean heading and position kept.
fn centred(placements: Vec<Placement>) -> Vec<Placement> {
    let n = placements.len().max(1) as f64;
    let mean_shift = placements.iter().map(|p| p.shift).sum::<Vector2<f64>>() / n;
    let mean_angle = placements.iter().map(|p| p.angle_rad).sum::<f64>() / n;
    placements
        .into_iter()
        .map(|p| Placement {
            angle_rad: p.angle_rad - mean_angle,
            shift: p.shift - mean_shift,
            matched: p.matched,
        })
        .collect()
}

/// The turn (within [`MAX_RELATIVE_TURN_DEG`], in [`TURN_STEP_DEG`] steps) and shift
/// ([`offset_onto`]) laying the most of `from`'s buoys on `onto`'s, refined by a least-squares
/// turn over those within [`OFFSET_INLIER_M`] when at least [`MIN_TURN_PAIRS`] are. A search,
/// not a fit from the unturned map: the far buoys of two maps turned by their compasses lie
/// metres apart, and a fit from the pairs near at first can turn the wrong way.
fn place_onto(from: &[Vector2<f64>], onto: &[Vector2<f64>]) -> Placement {
    place_near(from, onto, 0.0, MAX_RELATIVE_TURN_DEG)
}

/// [`place_onto`] with the turns searched within `half_range_deg` of `around_rad`.
fn place_near(
    from: &[Vector2<f64>],
    onto: &[Vector2<f64>],
    around_rad: f64,
    half_range_deg: f64,
) -> Placement {
    let index = NearIndex::new(onto, OFFSET_INLIER_M);
    let steps = (half_range_deg / TURN_STEP_DEG).round() as i64;
    let mut best = Placement::NONE;
    // Turns nearest the middle first, so that a tie keeps the nearer turn.
    let mut turns: Vec<i64> = (-steps..=steps).collect();
    turns.sort_by_key(|k| k.abs());
    for k in turns {
        let angle_rad = around_rad + (k as f64 * TURN_STEP_DEG).to_radians();
        if angle_rad.abs() > MAX_RELATIVE_TURN_DEG.to_radians() + 1e-9 {
            continue;
        }
        let laid: Vec<Vector2<f64>> = from.iter().map(|p| turned(*p, angle_rad)).collect();
        let (shift, matched) = offset_onto(&laid, &index);
        if matched > best.matched {
            best = Placement {
                angle_rad,
                shift,
                matched,
            };
        }
    }
    if best.matched == 0 {
        return Placement::NONE;
    }
    let pairs: Vec<(Vector2<f64>, Vector2<f64>)> = from
        .iter()
        .filter_map(|p| {
            let q = best.apply(*p);
            index.nearest_within(q).map(|d| (*p, q + d))
        })
        .collect();
    if pairs.len() < MIN_TURN_PAIRS {
        return best;
    }
    let Some((angle_rad, mean_from, mean_onto)) = turn_between(pairs.iter().copied()) else {
        return best;
    };
    if angle_rad.abs() > MAX_RELATIVE_TURN_DEG.to_radians() {
        return best;
    }
    Placement {
        angle_rad,
        shift: mean_onto - turned(mean_from, angle_rad),
        matched: best.matched,
    }
}

/// The shift (at most [`MAX_RELATIVE_OFFSET_M`]) laying the most of `from` within
/// [`OFFSET_INLIER_M`] of `onto`, refined to those buoys' mean; zero when fewer than
/// [`MIN_OFFSET_INLIERS`] agree.
fn offset_onto(from: &[Vector2<f64>], onto: &NearIndex) -> (Vector2<f64>, usize) {
    let inliers = |shift: Vector2<f64>| -> Vec<Vector2<f64>> {
        from.iter()
            .filter_map(|p| onto.nearest_within(p + shift).map(|d| shift + d))
            .collect()
    };
    let mut best: Option<(usize, f64, Vector2<f64>)> = None;
    // Most buoy pairs of two maps give about the same shift: each is tried once to a tenth of
    // the inlier distance.
    let mut tried = std::collections::HashSet::new();
    for p in from {
        for o in onto.points() {
            let shift = o - p;
            if shift.norm() > MAX_RELATIVE_OFFSET_M {
                continue;
            }
            let key = (
                (shift.x * 10.0 / OFFSET_INLIER_M).round() as i64,
                (shift.y * 10.0 / OFFSET_INLIER_M).round() as i64,
            );
            if !tried.insert(key) {
                continue;
            }
            let n = inliers(shift).len();
            let better = best
                .as_ref()
                .is_none_or(|(bn, bd, _)| n > *bn || (n == *bn && shift.norm() < *bd));
            if better {
                best = Some((n, shift.norm(), shift));
            }
        }
    }
    match best {
        Some((n, _, shift)) if n >= MIN_OFFSET_INLIERS => {
            let agreeing = inliers(shift);
            let refined = agreeing.iter().sum::<Vector2<f64>>() / agreeing.len().max(1) as f64;
            (refined, agreeing.len())
        }
        _ => (Vector2::zeros(), 0),
    }
}

/// Match one map's buoys to the clusters so far (nearest pair first, inside the gate, at most one
/// buoy of this map a cluster), start new clusters for the rest; returns (buoy id, cluster).
fn fuse_buoys_of(
    map: &FarmMap,
    placement: &Placement,
    frame: &LocalFrame,
    clusters: &mut Vec<BuoyCluster>,
) -> Vec<(usize, usize)> {
    let usable: Vec<(&BuoyEstimate, Vector2<f64>, Matrix2<f64>)> = map
        .buoys
        .iter()
        .filter_map(|b| {
            let (north_m, east_m) = frame.to_local(b.lat, b.lon);
            let position = placement.apply(Vector2::new(north_m, east_m));
            let covariance = placement.covariance(sane_covariance(b.cov_ne_m2)?);
            position
                .iter()
                .all(|v| v.is_finite())
                .then_some((b, position, covariance))
        })
        .collect();

    let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
    for (i, (_, position, covariance)) in usable.iter().enumerate() {
        for (c, cluster) in clusters.iter().enumerate() {
            let innovation = position - cluster.position();
            let nav = Matrix2::identity() * (2.0 * RELATIVE_NAV_STD_M * RELATIVE_NAV_STD_M);
            let Some(inverse) = (covariance + cluster.covariance() + nav).try_inverse() else {
                continue;
            };
            let d2 = (innovation.transpose() * inverse * innovation)[(0, 0)];
            if d2 <= BUOY_GATE_CHI2 {
                candidates.push((d2, i, c));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));

    let mut assigned: Vec<Option<usize>> = vec![None; usable.len()];
    let mut taken = vec![false; clusters.len()];
    for (_, i, c) in candidates {
        if assigned[i].is_none() && !taken[c] {
            assigned[i] = Some(c);
            taken[c] = true;
        }
    }

    let mut index = Vec::with_capacity(usable.len());
    for ((buoy, position, covariance), cluster) in usable.into_iter().zip(assigned) {
        let source = Source {
            vehicle_id: map.vehicle_id.clone(),
            id: buoy.id,
            detections: buoy.count,
        };
        let c = match cluster {
            Some(c) => c,
            None => {
                clusters.push(BuoyCluster {
                    information: Matrix2::zeros(),
                    information_position: Vector2::zeros(),
                    sources: Vec::new(),
                    last_seen_unix_s: None,
                });
                clusters.len() - 1
            }
        };
        clusters[c].add(
            position,
            covariance,
            source,
            buoy.last_seen_unix_s.filter(|t| t.is_finite()),
        );
        index.push((buoy.id, c));
    }
    index
}

/// Add one vehicle's line to the line it shares a fused buoy with, or one that lies on it, or a
/// new one.
fn fuse_line(
    map: &FarmMap,
    line: &LineEstimate,
    placement: &Placement,
    buoy_index: &[(usize, usize)],
    frame: &LocalFrame,
    clusters: &mut Vec<LineCluster>,
) {
    let (sn, se) = frame.to_local(line.start.lat, line.start.lon);
    let (en, ee) = frame.to_local(line.end.lat, line.end.lon);
    let (mut start, mut end) = (
        placement.apply(Vector2::new(sn, se)),
        placement.apply(Vector2::new(en, ee)),
    );
    if !(start.iter().chain(end.iter()).all(|v| v.is_finite())) || (end - start).norm() == 0.0 {
        return;
    }
    let std_m = if line.lateral_std_m.is_finite() {
        line.lateral_std_m.max(MIN_LINE_STD_M)
    } else {
        return;
    };
    let buoys: Vec<usize> = line
        .buoy_ids
        .iter()
        .filter_map(|id| buoy_index.iter().find(|(b, _)| b == id).map(|(_, c)| *c))
        .collect();
    let detections = map
        .buoys
        .iter()
        .filter(|b| line.buoy_ids.contains(&b.id))
        .map(|b| b.count)
        .sum();
    let source = Source {
        vehicle_id: map.vehicle_id.clone(),
        id: line.id,
        detections,
    };

    let shares_buoy = |c: &LineCluster| buoys.iter().any(|b| c.buoys.contains(b));
    let lies_on = |c: &LineCluster| lies_on_line(c.start(), c.end(), start, end);
    let found = clusters
        .iter()
        .position(|c| !c.sources.iter().any(|s| s.vehicle_id == map.vehicle_id) && shares_buoy(c))
        .or_else(|| {
            clusters.iter().position(|c| {
                !c.sources.iter().any(|s| s.vehicle_id == map.vehicle_id) && lies_on(c)
            })
        });
    let weight = 1.0 / (std_m * std_m);
    match found {
        Some(c) => {
            let cluster = &mut clusters[c];
            if (end - start).dot(&(cluster.end() - cluster.start())) < 0.0 {
                std::mem::swap(&mut start, &mut end);
            }
            cluster.start_weighted += start * weight;
            cluster.end_weighted += end * weight;
            cluster.weight += weight;
            for b in buoys {
                if !cluster.buoys.contains(&b) {
                    cluster.buoys.push(b);
                }
            }
            cluster.sources.push(source);
        }
        None => clusters.push(LineCluster {
            start_weighted: start * weight,
            end_weighted: end * weight,
            weight,
            buoys,
            sources: vec![source],
        }),
    }
}

/// Whether the segment `start`-`end` runs along the line `a`-`b`: close across it at its midpoint
/// and nearly parallel.
fn lies_on_line(a: Vector2<f64>, b: Vector2<f64>, start: Vector2<f64>, end: Vector2<f64>) -> bool {
    let along = b - a;
    let other = end - start;
    let (Some(unit), Some(other_unit)) = (along.try_normalize(0.0), other.try_normalize(0.0))
    else {
        return false;
    };
    let cos = unit.dot(&other_unit).abs().min(1.0);
    if cos.acos().to_degrees() > LINE_HEADING_GATE_DEG {
        return false;
    }
    let midpoint = (start + end) / 2.0 - a;
    let across_m = (midpoint.x * unit.y - midpoint.y * unit.x).abs();
    across_m <= LINE_LATERAL_GATE_M
}

/// The covariance if it is a finite symmetric positive-definite 2x2, floored; else `None` (the
/// buoy is left out rather than poisoning the fused map).
fn sane_covariance(cov: [[f64; 2]; 2]) -> Option<Matrix2<f64>> {
    let m = Matrix2::new(cov[0][0], cov[0][1], cov[1][0], cov[1][1]);
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let symmetric = (m + m.transpose()) / 2.0;
    let eigen = symmetric.symmetric_eigen();
    if eigen.eigenvalues.iter().any(|v| *v < 0.0) {
        return None;
    }
    let floored = eigen.eigenvalues.map(|v| v.max(MIN_BUOY_VARIANCE_M2));
    Some(eigen.eigenvectors * Matrix2::from_diagonal(&floored) * eigen.eigenvectors.transpose())
}

fn information_of(covariance: Matrix2<f64>) -> Matrix2<f64> {
    covariance
        .try_inverse()
        .unwrap_or_else(|| Matrix2::identity() / MIN_BUOY_VARIANCE_M2)
}

fn fused_buoy(id: usize, cluster: &BuoyCluster, frame: &LocalFrame) -> FusedBuoy {
    let position = cluster.position();
    let covariance = cluster.covariance();
    let (lat, lon) = frame.to_geo(position.x, position.y);
    FusedBuoy {
        estimate: BuoyEstimate {
            id,
            lat,
            lon,
            north_m: position.x,
            east_m: position.y,
            cov_ne_m2: [
                [covariance[(0, 0)], covariance[(0, 1)]],
                [covariance[(1, 0)], covariance[(1, 1)]],
            ],
            count: cluster.sources.iter().map(|s| s.detections).sum(),
            last_seen_unix_s: cluster.last_seen_unix_s,
        },
        sources: cluster.sources.clone(),
    }
}

fn map_point(point: Vector2<f64>, frame: &LocalFrame) -> MapPoint {
    let (lat, lon) = frame.to_geo(point.x, point.y);
    MapPoint {
        lat,
        lon,
        north_m: point.x,
        east_m: point.y,
    }
}

fn fused_line(id: usize, cluster: &LineCluster, frame: &LocalFrame) -> FusedLine {
    let (start, end) = (cluster.start(), cluster.end());
    let direction = end - start;
    let mut buoy_ids = cluster.buoys.clone();
    buoy_ids.sort_unstable();
    FusedLine {
        estimate: LineEstimate {
            id,
            start: map_point(start, frame),
            end: map_point(end, frame),
            heading_deg: direction
                .y
                .atan2(direction.x)
                .to_degrees()
                .rem_euclid(360.0),
            lateral_std_m: 1.0 / cluster.weight.sqrt(),
            buoy_ids,
        },
        sources: cluster.sources.clone(),
    }
}

#[cfg(test)]
pub(crate) mod tests;
