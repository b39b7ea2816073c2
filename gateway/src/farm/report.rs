//! What a visit found of each buoy: against the prior the operator gave (found or missing, and
//! how far from where the prior put it) and against the previous visit's fused map (still there,
//! moved by how much with what uncertainty, removed, or new). Pure, over fused maps.

use nalgebra::{Matrix2, Vector2};
use protocol::geo::LocalFrame;
use protocol::FarmPrior;
use serde::{Deserialize, Serialize};

use super::fusion::{FusedFarmMap, RELATIVE_NAV_STD_M};
use super::plane::{turn_between, turned, NearIndex};
use line_lay::{line_corrections, BuoySlot};

mod line_lay;

/// A mapped buoy farther than this share of the prior's smaller spacing (between lines, between
/// buoys of a line) from a prior buoy is not that buoy: half-way is where it would be as close to
/// the next one.
pub const PRIOR_MATCH_SHARE_OF_SPACING: f64 = 0.5;

/// A buoy is reported as moved since the previous visit when the move is this many standard
/// deviations of its uncertainty (both visits' covariances along the move and each visit's
/// navigation, [`RELATIVE_NAV_STD_M`]) or more.
pub const MOVED_SIGMAS: f64 = 3.0;

/// Farther than this between visits (m), two buoys are not the same buoy however uncertain.
pub const SAME_BUOY_BETWEEN_VISITS_M: f64 = 10.0;

/// A buoy of the prior and what the visit found of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PriorBuoyFinding {
    pub line: usize,
    /// 0 at the line's start.
    pub index: usize,
    pub prior_north_m: f64,
    pub prior_east_m: f64,
    /// The fused map's buoy that is this one, if any.
    pub found: Option<usize>,
    /// How far the found buoy lies from where the prior put it.
    pub offset_m: Option<f64>,
}

/// A buoy compared with the previous visit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum VisitChange {
    /// In both visits; `moved` when the move is [`MOVED_SIGMAS`] of its uncertainty or more.
    Seen {
        buoy: usize,
        previous_buoy: usize,
        moved_m: f64,
        /// One standard deviation of `moved_m` from both visits' covariances.
        moved_std_m: f64,
        moved: bool,
    },
    /// In the previous visit's map and not in this one.
    Removed {
        previous_buoy: usize,
        north_m: f64,
        east_m: f64,
    },
    /// In this visit's map and not in the previous one.
    New { buoy: usize },
}

/// The buoys of a visit: against the prior, and against the previous visit when there is one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct BuoyReport {
    pub prior: Vec<PriorBuoyFinding>,
    /// How the prior was laid on the map before its buoys were matched.
    pub prior_alignment: PriorAlignment,
    pub found: usize,
    pub missing: usize,
    /// Empty when there is no previous visit.
    pub since_previous: Vec<VisitChange>,
    /// How far the whole map lies from the previous visit's (north, east; the median of the
    /// buoys seen in both, the two visits' navigation errors), m: taken off before a buoy's
    /// move is judged. Zero with fewer than three buoys in both or no previous visit.
    #[serde(default)]
    pub shift_since_previous_m: [f64; 2],
}

/// Compare the visit's fused map with the prior and the previous visit's fused map, both in
/// `frame`.
pub fn buoy_report(
    visit: &FusedFarmMap,
    prior: &FarmPrior,
    previous: Option<&FusedFarmMap>,
    frame: &LocalFrame,
) -> BuoyReport {
    let (prior_findings, prior_alignment) = against_prior(visit, prior, frame);
    let found = prior_findings.iter().filter(|f| f.found.is_some()).count();
    let (since_previous, shift) = previous
        .map(|p| since_previous(visit, p, frame))
        .unwrap_or_default();
    BuoyReport {
        missing: prior_findings.len() - found,
        found,
        prior: prior_findings,
        prior_alignment,
        since_previous,
        shift_since_previous_m: [shift.x, shift.y],
    }
}

/// How many times the prior is laid on the map before its buoys are matched.
const PRIOR_ALIGN_ROUNDS: usize = 6;

/// How many times each line is laid on its own ([`line_lay`]) after the whole prior.
const LINE_LAY_ROUNDS: usize = 3;

/// The prior laid on the visit's map: the rotation (about the prior's centre) and translation
/// that best put the prior's buoys on the matched mapped ones. A grower's prior is metres and
/// degrees off, and its far buoys would fall outside the gate though all are in the water.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PriorAlignment {
    /// The map's farm minus the prior's (north, east), m.
    pub shift_m: [f64; 2],
    /// The map's farm turned from the prior's, degrees clockwise.
    pub rotation_deg: f64,
    /// Prior buoys the alignment was fitted on.
    pub matched: usize,
}

/// Each prior buoy matched to the nearest unmatched fused buoy inside the gate (nearest pairs
/// first), once the prior is laid on the map ([`PriorAlignment`]).
fn against_prior(
    visit: &FusedFarmMap,
    prior: &FarmPrior,
    frame: &LocalFrame,
) -> (Vec<PriorBuoyFinding>, PriorAlignment) {
    let layout = prior.layout(frame);
    let buoy_gap_m = prior.line_length_m / prior.buoys_per_line.saturating_sub(1).max(1) as f64;
    let smaller_spacing_m = if prior.lines > 1 {
        prior.spacing_m.min(buoy_gap_m)
    } else {
        buoy_gap_m
    };
    let gate_m = PRIOR_MATCH_SHARE_OF_SPACING * smaller_spacing_m;

    let mut findings: Vec<PriorBuoyFinding> = layout
        .iter()
        .flat_map(|line| {
            line.buoys_ne_m
                .iter()
                .enumerate()
                .map(move |(index, &(n, e))| PriorBuoyFinding {
                    line: line.index,
                    index,
                    prior_north_m: n,
                    prior_east_m: e,
                    found: None,
                    offset_m: None,
                })
        })
        .collect();
    let positions = visit.buoy_positions(frame);
    let raw: Vec<Vector2<f64>> = findings
        .iter()
        .map(|f| Vector2::new(f.prior_north_m, f.prior_east_m))
        .collect();
    let centre = frame.to_local(prior.center_lat, prior.center_lon);
    let centre = Vector2::new(centre.0, centre.1);
    let mut alignment = coarse_alignment(&raw, &positions, centre);
    for _ in 0..PRIOR_ALIGN_ROUNDS {
        let laid: Vec<Vector2<f64>> = raw.iter().map(|q| alignment.apply(*q)).collect();
        let pairs = nearest_pairs(&laid, &positions, gate_m);
        if let Some(fit) = Rigid::fit(&pairs, &raw, &positions, centre) {
            alignment = fit;
        }
    }
    // Then each line on its own, from the buoys the whole prior matched.
    let slots: Vec<BuoySlot> = findings
        .iter()
        .map(|f| BuoySlot {
            line: f.line,
            along: 2.0 * f.index as f64 / prior.buoys_per_line.saturating_sub(1).max(1) as f64
                - 1.0,
        })
        .collect();
    let rigid: Vec<Vector2<f64>> = raw.iter().map(|q| alignment.apply(*q)).collect();
    let mut laid = rigid.clone();
    let mut matches = nearest_pairs(&laid, &positions, gate_m);
    for _ in 0..LINE_LAY_ROUNDS {
        let corrections = line_corrections(&slots, &rigid, &positions, &matches, gate_m);
        laid = rigid.iter().zip(&corrections).map(|(q, c)| q + c).collect();
        matches = nearest_pairs(&laid, &positions, gate_m);
    }
    for &(f, b) in &matches {
        findings[f].found = Some(visit.buoys[b].estimate.id);
        findings[f].offset_m = Some((positions[b] - raw[f]).norm());
    }
    let summary = PriorAlignment {
        shift_m: [alignment.shift.x, alignment.shift.y],
        rotation_deg: alignment.angle_rad.to_degrees(),
        matched: matches.len(),
    };
    (findings, summary)
}

/// The prior may be this far off the farm, m (a prior 20 m off is ordinary).
const PRIOR_ERROR_MAX_M: f64 = 25.0;
/// ... and turned by up to this, degrees, searched in [`PRIOR_TURN_STEP_DEG`] steps.
const PRIOR_TURN_MAX_DEG: f64 = 16.0;
const PRIOR_TURN_STEP_DEG: f64 = 1.0;
/// A laid prior buoy this close to a mapped one counts for the coarse alignment, m. Not much
/// tighter than the fused map is good (1.3-1.9 m RMS on the three-vehicle commercial runs,
/// with lines bowed 2 m): at 1.5 m the right turn kept so few buoys that a prior shifted by a
/// whole buoy gap along the lines (losing only the lines' ends) scored higher.
const COARSE_INLIER_M: f64 = 3.0;
/// The translations tried for each turn put one of this many prior buoys nearest the centre on
/// a mapped buoy.
const COARSE_ANCHORS: usize = 6;

/// The turn and shift that lay the most prior buoys within [`COARSE_INLIER_M`] of a mapped one.
/// A search, not a local fit: a prior a few metres across the lines and a degree or two off is
/// as near the wrong line as the right one at the farm's ends, and only the whole pattern
/// (a shift by a line leaves a line unmatched) tells them apart.
fn coarse_alignment(
    prior: &[Vector2<f64>],
    mapped: &[Vector2<f64>],
    centre: Vector2<f64>,
) -> Rigid {
    let index = NearIndex::new(mapped, COARSE_INLIER_M);
    let mut anchors: Vec<usize> = (0..prior.len()).collect();
    anchors.sort_by(|&a, &b| {
        (prior[a] - centre)
            .norm()
            .total_cmp(&(prior[b] - centre).norm())
    });
    anchors.truncate(COARSE_ANCHORS);
    let steps = (PRIOR_TURN_MAX_DEG / PRIOR_TURN_STEP_DEG).round() as i64;
    let mut best: Option<(usize, f64, Rigid)> = None;
    for k in -steps..=steps {
        let turned = Rigid {
            centre,
            angle_rad: (k as f64 * PRIOR_TURN_STEP_DEG).to_radians(),
            shift: Vector2::zeros(),
        };
        let laid: Vec<Vector2<f64>> = prior.iter().map(|q| turned.apply(*q)).collect();
        for &a in &anchors {
            for p in mapped {
                let shift = p - laid[a];
                if shift.norm() > PRIOR_ERROR_MAX_M {
                    continue;
                }
                // The shift one anchor gives carries that buoy's own error (metres in a fleet's
                // map): moved by the mean of what it lays near, then judged.
                let near: Vec<Vector2<f64>> = laid
                    .iter()
                    .filter_map(|q| index.nearest_within(q + shift))
                    .collect();
                let shift = shift + near.iter().sum::<Vector2<f64>>() / near.len().max(1) as f64;
                let (count, spread) = laid
                    .iter()
                    .filter_map(|q| index.nearest_within(q + shift))
                    .fold((0usize, 0.0), |(n, s), d| (n + 1, s + d.norm()));
                let better = best
                    .as_ref()
                    .is_none_or(|(n, s, _)| count > *n || (count == *n && spread < *s));
                if better {
                    best = Some((count, spread, Rigid { shift, ..turned }));
                }
            }
        }
    }
    best.map_or(Rigid::identity(centre), |(_, _, r)| r)
}

/// A turn by `angle_rad` (clockwise, north to east) about `centre`, then a shift.
#[derive(Debug, Clone, Copy)]
struct Rigid {
    centre: Vector2<f64>,
    angle_rad: f64,
    shift: Vector2<f64>,
}

impl Rigid {
    fn identity(centre: Vector2<f64>) -> Self {
        Self {
            centre,
            angle_rad: 0.0,
            shift: Vector2::zeros(),
        }
    }

    fn apply(&self, q: Vector2<f64>) -> Vector2<f64> {
        self.centre + turned(q - self.centre, self.angle_rad) + self.shift
    }

    /// The least-squares turn and shift taking the matched prior buoys onto the mapped ones;
    /// `None` with fewer than two pairs.
    fn fit(
        pairs: &[(usize, usize)],
        prior: &[Vector2<f64>],
        mapped: &[Vector2<f64>],
        centre: Vector2<f64>,
    ) -> Option<Self> {
        if pairs.len() < 2 {
            return None;
        }
        let (turn, mean_q, mean_p) =
            turn_between(pairs.iter().map(|&(f, b)| (prior[f], mapped[b])))?;
        let angle_rad = if pairs.len() >= 3 { turn } else { 0.0 };
        let turned = Rigid {
            centre,
            angle_rad,
            shift: Vector2::zeros(),
        };
        Some(Rigid {
            shift: mean_p - turned.apply(mean_q),
            ..turned
        })
    }
}

/// `a[i]` and `b[j]` paired nearest first inside `gate_m`, each used once.
fn nearest_pairs(a: &[Vector2<f64>], b: &[Vector2<f64>], gate_m: f64) -> Vec<(usize, usize)> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, p) in a.iter().enumerate() {
        for (j, q) in b.iter().enumerate() {
            let d = (p - q).norm();
            if d <= gate_m {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let (mut a_taken, mut b_taken) = (vec![false; a.len()], vec![false; b.len()]);
    let mut out = Vec::new();
    for (_, i, j) in pairs {
        if !a_taken[i] && !b_taken[j] {
            a_taken[i] = true;
            b_taken[j] = true;
            out.push((i, j));
        }
    }
    out
}

/// Buoys of the two visits paired nearest first (inside [`SAME_BUOY_BETWEEN_VISITS_M`]); each
/// move is measured after the maps' common shift is taken off, its uncertainty both covariances
/// along the move and both visits' navigation. Returns the changes and the shift.
fn since_previous(
    visit: &FusedFarmMap,
    previous: &FusedFarmMap,
    frame: &LocalFrame,
) -> (Vec<VisitChange>, Vector2<f64>) {
    let local = |map: &FusedFarmMap| -> Vec<(Vector2<f64>, Matrix2<f64>)> {
        map.buoys
            .iter()
            .map(|b| {
                let (n, e) = frame.to_local(b.estimate.lat, b.estimate.lon);
                let c = b.estimate.cov_ne_m2;
                (
                    Vector2::new(n, e),
                    Matrix2::new(c[0][0], c[0][1], c[1][0], c[1][1]),
                )
            })
            .collect()
    };
    let (now, before) = (local(visit), local(previous));
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, (p, _)) in now.iter().enumerate() {
        for (j, (q, _)) in before.iter().enumerate() {
            let d = (p - q).norm();
            if d <= SAME_BUOY_BETWEEN_VISITS_M {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut now_taken: Vec<Option<usize>> = vec![None; now.len()];
    let mut before_taken = vec![false; before.len()];
    for (_, i, j) in pairs {
        if now_taken[i].is_none() && !before_taken[j] {
            now_taken[i] = Some(j);
            before_taken[j] = true;
        }
    }

    let shift = common_shift(
        now_taken
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.map(|j| now[i].0 - before[j].0))
            .collect(),
    );
    let nav_variance = 2.0 * RELATIVE_NAV_STD_M * RELATIVE_NAV_STD_M;
    let mut changes = Vec::new();
    for (i, matched) in now_taken.iter().enumerate() {
        let buoy = visit.buoys[i].estimate.id;
        match matched {
            Some(j) => {
                let (p, pc) = now[i];
                let (q, qc) = before[*j];
                let delta = p - q - shift;
                let moved_m = delta.norm();
                let direction = delta.try_normalize(0.0).unwrap_or(Vector2::x());
                let variance =
                    (direction.transpose() * (pc + qc) * direction)[(0, 0)] + nav_variance;
                let moved_std_m = variance.max(0.0).sqrt();
                changes.push(VisitChange::Seen {
                    buoy,
                    previous_buoy: previous.buoys[*j].estimate.id,
                    moved_m,
                    moved_std_m,
                    moved: moved_m > MOVED_SIGMAS * moved_std_m,
                });
            }
            None => changes.push(VisitChange::New { buoy }),
        }
    }
    for (j, taken) in before_taken.iter().enumerate() {
        if !taken {
            let (q, _) = before[j];
            changes.push(VisitChange::Removed {
                previous_buoy: previous.buoys[j].estimate.id,
                north_m: q.x,
                east_m: q.y,
            });
        }
    }
    (changes, shift)
}

/// The component-wise median of the paired buoys' displacements; zero with fewer than three.
fn common_shift(mut deltas: Vec<Vector2<f64>>) -> Vector2<f64> {
    if deltas.len() < 3 {
        return Vector2::zeros();
    }
    let mut median = |k: usize| {
        deltas.sort_by(|a, b| a[k].total_cmp(&b[k]));
        deltas[deltas.len() / 2][k]
    };
    Vector2::new(median(0), median(1))
}

#[cfg(test)]
mod tests;
