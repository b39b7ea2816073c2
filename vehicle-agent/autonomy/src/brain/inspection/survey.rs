//! The circuit round the prior farm, collecting rope and buoy detections, and the map it makes:
//! the lines placed from the circuit's ropes, else from the buoy map, else left at the prior.

use crate::perception::{BuoyClusterer, FarmMap, MapBuoy, VbgmmConfig};
use hardware::pose::{wrap_angle, PoseEstimate};

use super::geometry::{phase_point, LineGeom};
use super::{Inspection, MapSource, MissionStep, Phase, PROGRESS_BEFORE_LINES, PROGRESS_TRANSIT};
use crate::brain::perceive::Sidescan;
use crate::brain::steer::Steer;
use crate::brain::survey_map::{lines_from_ropes, PriorShape};

impl Inspection {
    /// The circuit round the prior farm, leg by leg; at its end the map places the lines.
    pub(super) fn survey(
        &mut self,
        corner: usize,
        pose: &PoseEstimate,
        sss: &mut Sidescan,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let speed = self.plan.speed_mps;
        let k = self.corners.len().saturating_sub(1).max(1);
        let (a, b) = (
            self.corners[corner.min(k - 1)],
            self.corners[(corner + 1).min(k)],
        );
        let los = self
            .los
            .segment((a[0], a[1]), (b[0], b[1]), pose.north_m, pose.east_m);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if los.along_m >= len - tu.arrival_m {
            if corner + 1 >= k {
                self.build_map(sss);
                self.circuit_lines = Some(self.lines.clone());
                // Buoys are still collected along the lines: they pass 3 m away
                // there, and the final map clusters every detection.
                sss.survey_rope_depth_m = None;
                // The assigned lines in the order nearest from here, on the lines as mapped.
                self.order_passes([pose.north_m, pose.east_m]);
                self.phase = if self.passes.is_empty() {
                    Phase::Return
                } else {
                    Phase::Approach { pass: 0 }
                };
            } else {
                self.phase = Phase::Survey { corner: corner + 1 };
            }
            return None;
        }
        let steer = Steer::Go {
            heading_rad: los.heading_setpoint_rad,
            depth_m: tu.survey_depth_m,
            speed_mps: speed,
            sonar_on: true,
            turn_rate_radps: 0.0,
        };
        let p = PROGRESS_TRANSIT
            + (PROGRESS_BEFORE_LINES - PROGRESS_TRANSIT)
                * (corner as f64 + (los.along_m / len).clamp(0.0, 1.0))
                / k as f64;
        self.emit(steer, phase_point("survey"), p, true)
    }

    /// Cluster every buoy detection so far into the buoy map; false when there is nothing to map.
    pub(super) fn cluster_buoys(&mut self, sss: &Sidescan) -> bool {
        let expected_buoys = self.plan.lines.iter().map(|l| l.buoys.len()).sum::<usize>();
        let clusterer = BuoyClusterer {
            config: VbgmmConfig::default(),
            max_components: expected_buoys.max(1),
        };
        let Ok(mixture) = clusterer.fit(sss.buoy_points()) else {
            return false;
        };
        let buoys: Vec<(MapBuoy, usize)> = mixture
            .components
            .iter()
            .map(|c| (MapBuoy::from(c), c.count.round().max(0.0) as usize))
            .collect();
        let any = !buoys.is_empty();
        self.mapped = Some(buoys);
        any
    }

    /// The farm's lines from the circuit: from its rope detections when a rope stands out, else
    /// from the buoy map; the buoys are clustered either way.
    fn build_map(&mut self, sss: &Sidescan) {
        let clustered = self.cluster_buoys(sss);
        let prior = PriorShape {
            center: [self.plan.center.north_m, self.plan.center.east_m],
            heading_rad: self.plan.heading_rad,
            lines: self.lines.len(),
            spacing_m: self.plan.spacing_m,
            line_length_m: self.plan.line_length_m,
            heading_tolerance_rad: self.tuning.map_heading_tolerance_rad,
        };
        if let Some(farm) = lines_from_ropes(sss.survey_ropes(), &prior) {
            self.lines = farm.lines;
            self.map_source = MapSource::Ropes;
            return;
        }
        if !clustered {
            return;
        }
        let buoys: Vec<MapBuoy> = self.mapped.iter().flatten().map(|(b, _)| *b).collect();
        let Ok(fit) = FarmMap::fit(
            &buoys,
            self.plan.heading_rad,
            self.tuning.map_heading_tolerance_rad,
            self.lines.len(),
        ) else {
            return;
        };
        if fit.lines.len() != self.lines.len() {
            return;
        }
        // Lines the prior's spacing cannot explain are clutter, not the farm.
        let spacing_ok = fit.lines.windows(2).all(|w| {
            let a = LineGeom {
                start: w[0].start,
                end: w[0].end,
            };
            let mid = [
                (w[1].start[0] + w[1].end[0]) / 2.0,
                (w[1].start[1] + w[1].end[1]) / 2.0,
            ];
            let d = crate::brain::perceive::distance_to_line(a.start, a.end, mid);
            (d - self.plan.spacing_m).abs() <= 0.3 * self.plan.spacing_m
        });
        if !spacing_ok {
            return;
        }
        let flipped =
            wrap_angle(fit.heading_rad - self.plan.heading_rad).abs() > std::f64::consts::FRAC_PI_2;
        let mut lines: Vec<LineGeom> = fit
            .lines
            .iter()
            .map(|l| {
                let g = LineGeom {
                    start: l.start,
                    end: l.end,
                };
                if flipped {
                    LineGeom {
                        start: g.end,
                        end: g.start,
                    }
                } else {
                    g
                }
            })
            .collect();
        if flipped {
            lines.reverse();
        }
        // A line shorter than half the prior's length lost buoys: keep the prior's length, centred.
        for (i, l) in lines.iter_mut().enumerate() {
            let prior = self.lines[i];
            if l.length_m() < 0.5 * prior.length_m() {
                let mid = [(l.start[0] + l.end[0]) / 2.0, (l.start[1] + l.end[1]) / 2.0];
                let h = l.heading_rad();
                let half = prior.length_m() / 2.0;
                *l = LineGeom {
                    start: [mid[0] - half * h.cos(), mid[1] - half * h.sin()],
                    end: [mid[0] + half * h.cos(), mid[1] + half * h.sin()],
                };
            }
        }
        self.lines = lines;
        self.map_source = MapSource::Buoys;
    }
}
