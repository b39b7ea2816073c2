//! The scene of a finished run for after-action review: the true farm next to what the vehicle
//! believed (its buoy map, its lines) and the sidescan detections it projected, all in the local
//! frame. Written as `scene.json` by `simulate --log-dir`; reads truth only to report it.

use serde::Serialize;

use autonomy::brain::Autonomy;
use sim::Truth;

/// A point (north, east), m.
pub type Ne = [f64; 2];

/// True and believed farm after a run.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    /// The true ropes as polylines.
    pub true_ropes: Vec<Vec<Ne>>,
    /// The true buoys still in the water.
    pub true_buoys: Vec<Ne>,
    /// The mapped buoys (cluster means).
    pub mapped_buoys: Vec<Ne>,
    /// The lines the vehicle steered by at the end (prior, map or rope fits), start and end.
    pub believed_lines: Vec<[Ne; 2]>,
    /// The lines as the circuit placed them, before the passes refined them.
    pub circuit_lines: Vec<[Ne; 2]>,
    /// Every buoy detection, projected through the estimate at its ping.
    pub buoy_detections: Vec<Ne>,
    /// The signal-change ratio of each buoy detection (how much brighter than its background).
    pub buoy_detection_ratios: Vec<f64>,
    /// Every rope detection the rope tracker accepted.
    pub rope_detections: Vec<Ne>,
    /// The circuit's rope detections, from which the farm's lines were placed.
    pub survey_rope_detections: Vec<Ne>,
    /// The signal-change ratio of each of the circuit's rope detections.
    pub survey_rope_ratios: Vec<f64>,
}

impl Scene {
    /// The scene of `autonomy` against `truth`.
    pub fn capture(autonomy: &Autonomy, truth: &Truth) -> Self {
        let map = autonomy.farm_map();
        Self {
            true_ropes: truth
                .ropes()
                .iter()
                .map(|r| r.points.iter().map(|p| [p.north_m, p.east_m]).collect())
                .collect(),
            true_buoys: truth
                .buoys()
                .iter()
                .filter(|b| b.present)
                .map(|b| [b.north_m, b.east_m])
                .collect(),
            mapped_buoys: map
                .iter()
                .flat_map(|m| m.buoys.iter().map(|b| [b.north_m, b.east_m]))
                .collect(),
            believed_lines: map
                .iter()
                .flat_map(|m| {
                    m.lines.iter().map(|l| {
                        [
                            [l.start.north_m, l.start.east_m],
                            [l.end.north_m, l.end.east_m],
                        ]
                    })
                })
                .collect(),
            circuit_lines: autonomy.circuit_lines(),
            buoy_detections: autonomy.buoy_detections().to_vec(),
            buoy_detection_ratios: autonomy.buoy_detection_ratios().to_vec(),
            rope_detections: autonomy.rope_detections_log().to_vec(),
            survey_rope_detections: autonomy.survey_rope_detections().to_vec(),
            survey_rope_ratios: autonomy.survey_rope_ratios().to_vec(),
        }
    }
}
