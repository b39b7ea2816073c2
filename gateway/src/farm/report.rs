//! What a visit found of each buoy: against the prior the operator gave (found or missing, and
//! how far from where the prior put it) and against the previous visit's fused map (still there,
//! moved by how much with what uncertainty, removed, or new). Pure, over fused maps.

use nalgebra::{Matrix2, Vector2};
use protocol::geo::LocalFrame;
use protocol::FarmPrior;
use serde::{Deserialize, Serialize};

use super::fusion::{FusedFarmMap, RELATIVE_NAV_STD_M};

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
    let prior_findings = against_prior(visit, prior, frame);
    let found = prior_findings.iter().filter(|f| f.found.is_some()).count();
    let (since_previous, shift) = previous
        .map(|p| since_previous(visit, p, frame))
        .unwrap_or_default();
    BuoyReport {
        missing: prior_findings.len() - found,
        found,
        prior: prior_findings,
        since_previous,
        shift_since_previous_m: [shift.x, shift.y],
    }
}

/// Each prior buoy matched to the nearest unmatched fused buoy inside the gate, nearest pairs first.
fn against_prior(
    visit: &FusedFarmMap,
    prior: &FarmPrior,
    frame: &LocalFrame,
) -> Vec<PriorBuoyFinding> {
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
    let positions: Vec<(f64, f64)> = visit
        .buoys
        .iter()
        .map(|b| frame.to_local(b.estimate.lat, b.estimate.lon))
        .collect();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (f, finding) in findings.iter().enumerate() {
        for (b, &(n, e)) in positions.iter().enumerate() {
            let d = (n - finding.prior_north_m).hypot(e - finding.prior_east_m);
            if d <= gate_m {
                pairs.push((d, f, b));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut taken = vec![false; positions.len()];
    for (d, f, b) in pairs {
        if findings[f].found.is_none() && !taken[b] {
            findings[f].found = Some(visit.buoys[b].estimate.id);
            findings[f].offset_m = Some(d);
            taken[b] = true;
        }
    }
    findings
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
