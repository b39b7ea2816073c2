//! The preview's record of the path as it is flown: stretches of one kind (with their line and
//! side, or leg), thinned to the points that show its shape, the surface fixes, and its length.
//! Plain bookkeeping in the local frame; it decides nothing.

use protocol::{PathSegmentKind, Side};

/// Consecutive kept points are at least this far apart, m ...
const MIN_SPACING_M: f64 = 1.0;
/// ... and a point is kept once the course turned this much since the last one, rad ...
const KEEP_TURN_RAD: f64 = 3.0 * std::f64::consts::PI / 180.0;
/// ... or this far from it, m.
const MAX_SPACING_M: f64 = 25.0;

/// What a stretch is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PieceKey {
    pub segment: PathSegmentKind,
    pub line: Option<(usize, Side)>,
    pub leg: Option<usize>,
}

/// One stretch, local (north, east) points.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalPiece {
    pub key: PieceKey,
    pub points: Vec<[f64; 2]>,
}

/// The path so far.
#[derive(Debug, Clone, Default)]
pub struct PathRecorder {
    pieces: Vec<LocalPiece>,
    fixes: Vec<(String, [f64; 2])>,
    length_m: f64,
    last: Option<[f64; 2]>,
    kept_heading_rad: f64,
    lines_seen: bool,
}

impl PathRecorder {
    pub fn new() -> Self {
        Self::default()
    }

    /// The vehicle at `p` on course `heading_rad`, doing `key`.
    pub fn note(&mut self, key: PieceKey, p: [f64; 2], heading_rad: f64) {
        if let Some(last) = self.last {
            self.length_m += (p[0] - last[0]).hypot(p[1] - last[1]);
        }
        self.last = Some(p);
        let same = self.pieces.last().is_some_and(|piece| piece.key == key);
        if !same {
            if let Some(piece) = self.pieces.last_mut() {
                if piece.points.last() != Some(&p) {
                    piece.points.push(p);
                }
                if piece.key.segment == PathSegmentKind::GpsFix {
                    let name = self.fix_name();
                    self.fixes.push((name, p));
                }
            }
            self.lines_seen |= key.segment == PathSegmentKind::Line;
            self.pieces.push(LocalPiece {
                key,
                points: vec![p],
            });
            self.kept_heading_rad = heading_rad;
            return;
        }
        let Some(piece) = self.pieces.last_mut() else {
            return;
        };
        let Some(kept) = piece.points.last().copied() else {
            return;
        };
        let d = (p[0] - kept[0]).hypot(p[1] - kept[1]);
        let turned = hardware::pose::wrap_angle(heading_rad - self.kept_heading_rad).abs();
        if d >= MIN_SPACING_M && (turned >= KEEP_TURN_RAD || d >= MAX_SPACING_M) {
            piece.points.push(p);
            self.kept_heading_rad = heading_rad;
        }
    }

    fn fix_name(&self) -> String {
        match (self.fixes.len(), self.lines_seen) {
            (0, _) => "home fix".into(),
            (_, false) => "fix by the farm".into(),
            (_, true) => "fix between lines".into(),
        }
    }

    /// The path, ended at the last point noted: its stretches, fixes and length.
    pub fn finish(mut self) -> (Vec<LocalPiece>, Vec<NamedFix>, f64) {
        if let (Some(piece), Some(p)) = (self.pieces.last_mut(), self.last) {
            if piece.points.last() != Some(&p) {
                piece.points.push(p);
            }
            if piece.key.segment == PathSegmentKind::GpsFix {
                let name = self.fix_name();
                self.fixes.push((name, p));
            }
        }
        (self.pieces, self.fixes, self.length_m)
    }
}

/// A GPS fix on the path: what it is for ("home fix", "fix by the farm", ...) and where, north/east m.
pub type NamedFix = (String, [f64; 2]);

#[cfg(test)]
mod tests {
    use super::*;

    fn key(segment: PathSegmentKind) -> PieceKey {
        PieceKey {
            segment,
            line: None,
            leg: None,
        }
    }

    #[test]
    fn stretches_join_end_to_start_and_straight_runs_are_thinned() {
        let mut r = PathRecorder::new();
        r.note(key(PathSegmentKind::GpsFix), [0.0, 0.0], 0.0);
        r.note(key(PathSegmentKind::GpsFix), [0.0, 0.0], 0.0);
        for k in 1..=100 {
            r.note(key(PathSegmentKind::Transit), [k as f64 * 0.5, 0.0], 0.0);
        }
        r.note(key(PathSegmentKind::Survey), [50.0, 0.5], 1.5);
        let (pieces, fixes, length) = r.finish();
        assert_eq!(pieces.len(), 3);
        assert_eq!(fixes, vec![("home fix".to_string(), [0.5, 0.0])]);
        let transit = &pieces[1].points;
        assert_eq!(transit.first(), Some(&[0.5, 0.0]));
        assert_eq!(
            transit.last(),
            Some(&[50.0, 0.5]),
            "ends where the next begins"
        );
        assert!(
            transit.len() <= 5,
            "a straight 50 m in a few points: {transit:?}"
        );
        assert!(
            (length - 50.5).abs() < 0.01,
            "50 m north, then 0.5 m east: {length}"
        );
    }
}
