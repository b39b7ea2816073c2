//! Perception scored on simulated passes: fly straight passes along every line on both sides and one
//! circuit round the farm over the simulator's true farm and sonar synthesis, feed the pings through
//! the real [`Perception`] pipeline, and score rope detections and the buoy map against the truth.
//!
//! Evaluation only: truth flies the vehicle and scores the output, but the pipeline itself sees
//! pings and a pose, never the truth. No clock or IO; the vehicle is flown kinematically.

use crate::harness::run::{LINE_DEPTH_M, LINE_SPEED_MPS, STANDOFF_M};
use autonomy::brain::config::InspectionTuning;
use autonomy::perception::error::PerceptionError;
use autonomy::perception::farm_map::FarmMapFit;
use autonomy::perception::pipeline::{farm_lines, LocatedDetection, Perception, PipelineConfig};
use autonomy::perception::vbgmm::Mixture;
use autonomy::perception::DetectionKind;
use hardware::pose::PoseEstimate;
use hardware::{Side, SonarPing};
use serde::Serialize;
use sim::environment::Environment;
use sim::evaluate::BUOY_MATCH_M;
use sim::farm::Farm;
use sim::sonar::{PingGeometry, Sidescan, SonarParams};
use sim::Scenario;

/// A rope detection within this horizontal distance of the true rope in the beam counts, m.
pub const ROPE_TOLERANCE_M: f64 = 0.5;
/// Propeller speed per m/s of speed through the water (sim: "620 rpm is about 1 m/s").
const RPM_PER_MPS: f64 = 620.0;
/// A buoy detection within this distance of a true buoy is a detection of that buoy, m.
const BUOY_DETECTION_RADIUS_M: f64 = 1.5;

/// How the evaluation flies and scores; defaults are the autonomy's own geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluateOptions {
    /// World seed: farm shape and sonar noise, as `SimWorld::new(scenario, seed)`.
    pub seed: u64,
    /// Lateral distance of the passes from the rope, m.
    pub standoff_m: f64,
    pub line_depth_m: f64,
    pub line_speed_mps: f64,
    /// Straight run before each line's first buoy and past its last, m.
    pub lead_m: f64,
    /// Distance of the circuit outside the prior farm's outline, m.
    pub survey_margin_m: f64,
    pub survey_depth_m: f64,
    pub survey_speed_mps: f64,
    /// Constant navigation error added to the pose the pipeline sees (north, east), m.
    pub nav_offset_m: [f64; 2],
    /// Rope detection tolerance, m.
    pub rope_tolerance_m: f64,
    /// A mapped buoy within this distance of a true one matches it, m.
    pub buoy_match_m: f64,
    /// How far the fitted lines may turn from the prior heading, rad.
    pub heading_tolerance_rad: f64,
    pub pipeline: PipelineConfig,
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        let tuning = InspectionTuning::default();
        EvaluateOptions {
            seed: 1,
            standoff_m: STANDOFF_M,
            line_depth_m: LINE_DEPTH_M,
            line_speed_mps: LINE_SPEED_MPS,
            lead_m: tuning.lead_in_m,
            survey_margin_m: tuning.survey_margin_m,
            survey_depth_m: tuning.survey_depth_m,
            survey_speed_mps: LINE_SPEED_MPS,
            nav_offset_m: [0.0, 0.0],
            rope_tolerance_m: ROPE_TOLERANCE_M,
            buoy_match_m: BUOY_MATCH_M,
            heading_tolerance_rad: tuning.map_heading_tolerance_rad,
            pipeline: PipelineConfig::default(),
        }
    }
}

/// Rope detection on one straight pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PassScore {
    pub line: usize,
    /// Side of the rope the vehicle passed on, looking along the line.
    pub side: Side,
    /// Pings per side.
    pub pings: usize,
    /// Ping-sides with a true rope in the water column before the nadir.
    pub rope_in_view: usize,
    /// Rope detections placed in the frame.
    pub detections: usize,
    /// Detections within the tolerance of a true rope in that ping's beam.
    pub true_positives: usize,
    /// Ping-sides with a rope in view and a true detection.
    pub hits: usize,
    pub precision: f64,
    pub recall: f64,
    /// RMS horizontal error of the true positives, m.
    pub rms_error_m: Option<f64>,
}

/// What one true buoy got from the circuit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BuoyScore {
    pub id: usize,
    pub line: usize,
    /// Buoy detections within `BUOY_DETECTION_RADIUS_M` of it.
    pub detections: usize,
    /// Distance to its matched map buoy, m (`None`: unmatched).
    pub error_m: Option<f64>,
}

/// The buoy map after one circuit round the farm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CircuitScore {
    pub margin_m: f64,
    pub depth_m: f64,
    pub speed_mps: f64,
    pub pings: usize,
    /// Buoy detections placed in the frame.
    pub buoy_detections: usize,
    /// Of those, within `BUOY_DETECTION_RADIUS_M` of a true buoy.
    pub buoy_detections_on_buoys: usize,
    pub buoys_true: usize,
    /// Mixture components (mapped buoys).
    pub buoys_mapped: usize,
    /// True buoys matched one-to-one by a mapped buoy within `buoy_match_m`.
    pub buoys_matched: usize,
    /// Mapped buoys matching no true buoy.
    pub spurious: usize,
    pub buoy_rmse_m: Option<f64>,
    /// Lines the farm map fitted through the mapped buoys (0 when the fit failed).
    pub lines_fitted: usize,
    /// Per fitted line, distance of its midpoint from the nearest true rope, m.
    pub line_offset_errors_m: Vec<f64>,
    pub buoys: Vec<BuoyScore>,
}

/// The whole evaluation of one scenario and seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    pub scenario: String,
    pub seed: u64,
    pub nav_offset_m: [f64; 2],
    pub passes: Vec<PassScore>,
    pub circuit: CircuitScore,
}

impl Evaluation {
    /// True positives / detections over all passes.
    pub fn precision(&self) -> f64 {
        let tp: usize = self.passes.iter().map(|p| p.true_positives).sum();
        let d: usize = self.passes.iter().map(|p| p.detections).sum();
        ratio(tp, d)
    }

    /// Hits / ping-sides with a rope in view over all passes.
    pub fn recall(&self) -> f64 {
        let h: usize = self.passes.iter().map(|p| p.hits).sum();
        let v: usize = self.passes.iter().map(|p| p.rope_in_view).sum();
        ratio(h, v)
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// The simulated sea the evaluation flies through: true farm, seabed, sidescan.
struct Sea {
    farm: Farm,
    env: Environment,
    sonar: Sidescan,
    rate_hz: f64,
    t_s: f64,
}

/// One ping pair as the pipeline saw it.
struct PingPair<'a> {
    position: [f64; 2],
    heading_rad: f64,
    depth_m: f64,
    /// Height above the seabed: the nadir's slant range over a flat seabed, m.
    altitude_m: f64,
    /// Detections the pipeline placed from this pair (both sides).
    placed: &'a [LocatedDetection],
}

impl Sea {
    /// Fly a straight leg at constant speed, one ping pair per sonar period; `each` sees every pair.
    fn fly(
        &mut self,
        perception: &mut Perception,
        leg: ([f64; 2], [f64; 2]),
        depth_m: f64,
        speed_mps: f64,
        nav_offset_m: [f64; 2],
        mut each: impl FnMut(&Farm, &PingPair<'_>),
    ) -> Result<usize, PerceptionError> {
        let (a, b) = leg;
        let (dn, de) = (b[0] - a[0], b[1] - a[1]);
        let len = dn.hypot(de);
        let step_m = speed_mps / self.rate_hz;
        if len <= 0.0 || !(step_m > 0.0 && step_m.is_finite()) {
            return Ok(0);
        }
        let heading = de.atan2(dn);
        let steps = (len / step_m).floor() as usize;
        let mut placed_all = Vec::new();
        for i in 0..steps {
            let s = i as f64 * step_m;
            let (n, e) = (a[0] + dn / len * s, a[1] + de / len * s);
            let seabed = self.env.seabed_depth_m(n, e);
            let geometry = PingGeometry {
                north_m: n,
                east_m: e,
                depth_m,
                heading_rad: heading,
                seabed_depth_m: seabed,
                seabed_gradient: self.env.seabed_gradient(),
                rpm: RPM_PER_MPS * speed_mps,
                farm: &self.farm,
            };
            let pings: [SonarPing; 2] = [
                self.sonar.ping(&geometry, Side::Port),
                self.sonar.ping(&geometry, Side::Starboard),
            ];
            let pose = PoseEstimate {
                t_s: self.t_s,
                north_m: n + nav_offset_m[0],
                east_m: e + nav_offset_m[1],
                depth_m,
                heading_rad: heading,
                u_mps: speed_mps,
                altitude_m: Some(seabed - depth_m),
                ..PoseEstimate::default()
            };
            placed_all.clear();
            for ping in &pings {
                let (_, placed) = perception.on_ping(self.t_s, ping, &pose)?;
                placed_all.extend(placed);
            }
            each(
                &self.farm,
                &PingPair {
                    position: [n, e],
                    heading_rad: heading,
                    depth_m,
                    altitude_m: seabed - depth_m,
                    placed: &placed_all,
                },
            );
            self.t_s += 1.0 / self.rate_hz;
        }
        Ok(steps)
    }
}

/// Where true ropes cross one side's beam plane: (north, east, slant range) per crossing.
fn rope_crossings(farm: &Farm, p: &PingPair<'_>, side: Side) -> Vec<(f64, f64, f64)> {
    let sign = match side {
        Side::Port => -1.0,
        Side::Starboard => 1.0,
    };
    let (sh, ch) = p.heading_rad.sin_cos();
    let (along, across) = ((ch, sh), (-sh * sign, ch * sign));
    let mut out = Vec::new();
    for rope in &farm.ropes {
        for w in rope.points.windows(2) {
            let rel = |n: f64, e: f64| {
                let (dn, de) = (n - p.position[0], e - p.position[1]);
                (dn * along.0 + de * along.1, dn * across.0 + de * across.1)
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
            if t * (y1 - y0) + y0 <= 0.0 {
                continue;
            }
            let n = w[0].north_m + t * (w[1].north_m - w[0].north_m);
            let e = w[0].east_m + t * (w[1].east_m - w[0].east_m);
            let depth = w[0].depth_m + t * (w[1].depth_m - w[0].depth_m);
            let y = y0 + t * (y1 - y0);
            out.push((n, e, y.hypot(depth - p.depth_m)));
        }
    }
    out
}

/// Running rope score of one pass.
#[derive(Default)]
struct RopeTally {
    pings: usize,
    in_view: usize,
    detections: usize,
    tp: usize,
    hits: usize,
    sq_err: f64,
}

impl RopeTally {
    /// Score one ping pair. `min_slant_m` is where the detector starts searching; a rope counts as
    /// in view between there and the nadir (and the sonar's range).
    fn add(&mut self, farm: &Farm, p: &PingPair<'_>, o: &EvaluateOptions, view_m: (f64, f64)) {
        self.pings += 1;
        for side in [Side::Port, Side::Starboard] {
            let crossings = rope_crossings(farm, p, side);
            let visible = crossings
                .iter()
                .any(|c| c.2 > view_m.0 && c.2 < view_m.1.min(p.altitude_m));
            self.in_view += usize::from(visible);
            let mut hit = false;
            for d in p
                .placed
                .iter()
                .filter(|d| d.side == side && d.detection.kind == DetectionKind::Rope)
            {
                self.detections += 1;
                // Score in the true frame: remove the navigation error the pose carried.
                let (n, e) = (d.north_m - o.nav_offset_m[0], d.east_m - o.nav_offset_m[1]);
                let err = crossings
                    .iter()
                    .map(|c| (c.0 - n).hypot(c.1 - e))
                    .fold(f64::INFINITY, f64::min);
                if err <= o.rope_tolerance_m {
                    self.tp += 1;
                    self.sq_err += err * err;
                    hit = true;
                }
            }
            self.hits += usize::from(hit && visible);
        }
    }

    fn score(&self, line: usize, side: Side) -> PassScore {
        PassScore {
            line,
            side,
            pings: self.pings,
            rope_in_view: self.in_view,
            detections: self.detections,
            true_positives: self.tp,
            hits: self.hits,
            precision: ratio(self.tp, self.detections),
            recall: ratio(self.hits, self.in_view),
            rms_error_m: (self.tp > 0).then(|| (self.sq_err / self.tp as f64).sqrt()),
        }
    }
}

/// The circuit round the prior farm at `margin_m` (the autonomy's survey rectangle: clockwise from
/// the corner before line 0's start, farm to starboard), closed.
pub fn survey_circuit(scenario: &Scenario, margin_m: f64) -> Vec<[f64; 2]> {
    let f = &scenario.farm;
    autonomy::perception::farm_map::farm_circuit(
        [
            f.center_n_m + scenario.prior.offset_n_m,
            f.center_e_m + scenario.prior.offset_e_m,
        ],
        (f.heading_deg + scenario.prior.heading_error_deg).to_radians(),
        f.lines,
        f.spacing_m,
        f.line_length_m,
        margin_m,
    )
}

/// Match true buoys to mapped ones one-to-one, closest pairs first, within `max_m`:
/// per true buoy the matched distance.
fn match_buoys(truth: &[[f64; 2]], mapped: &[[f64; 2]], max_m: f64) -> Vec<Option<f64>> {
    let mut pairs: Vec<(f64, usize, usize)> = truth
        .iter()
        .enumerate()
        .flat_map(|(i, t)| {
            mapped
                .iter()
                .enumerate()
                .map(move |(j, m)| ((t[0] - m[0]).hypot(t[1] - m[1]), i, j))
        })
        .filter(|p| p.0 <= max_m)
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![None; truth.len()];
    let mut used = vec![false; mapped.len()];
    for (d, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some(d);
            used[j] = true;
        }
    }
    out
}

/// Reject options no vehicle could fly: negative distances, non-positive speeds, depths out of
/// the water.
fn validate(o: &EvaluateOptions, seabed_depth_m: f64) -> Result<(), PerceptionError> {
    let bad = |name, value: f64, why| Err(PerceptionError::BadConfig { name, value, why });
    for (name, v) in [
        ("standoff_m", o.standoff_m),
        ("lead_m", o.lead_m),
        ("survey_margin_m", o.survey_margin_m),
        ("rope_tolerance_m", o.rope_tolerance_m),
        ("buoy_match_m", o.buoy_match_m),
    ] {
        if !(v >= 0.0 && v.is_finite()) {
            return bad(name, v, "must be a finite distance >= 0");
        }
    }
    for (name, v) in [
        ("line_speed_mps", o.line_speed_mps),
        ("survey_speed_mps", o.survey_speed_mps),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return bad(name, v, "must be a positive speed");
        }
    }
    for (name, v) in [
        ("line_depth_m", o.line_depth_m),
        ("survey_depth_m", o.survey_depth_m),
    ] {
        if !(v >= 0.0 && v < seabed_depth_m) {
            return bad(name, v, "must be between the surface and the seabed");
        }
    }
    if !o.nav_offset_m.iter().all(|v| v.is_finite()) {
        return bad("nav_offset_m", o.nav_offset_m[0], "must be finite");
    }
    Ok(())
}

/// Fly every line on both sides and one circuit, and score the pipeline against the truth.
pub fn evaluate(scenario: &Scenario, o: &EvaluateOptions) -> Result<Evaluation, PerceptionError> {
    let env = Environment::new(
        &scenario.environment,
        scenario.farm.center_n_m,
        scenario.farm.center_e_m,
    );
    validate(
        o,
        env.seabed_depth_m(scenario.farm.center_n_m, scenario.farm.center_e_m),
    )?;
    let farm = Farm::new(&scenario.farm, &env, &scenario.prior.missing_buoys, o.seed);
    let range_m = scenario.sonar.range_m;
    let resolution_m = range_m / scenario.sonar.samples.max(1) as f64;
    let view_m = (
        o.pipeline.detector.object_search_start as f64 * resolution_m,
        range_m,
    );
    let mut sea = Sea {
        sonar: Sidescan::new(&scenario.sonar, SonarParams::default(), o.seed),
        farm,
        env,
        rate_hz: scenario.sonar.rate_hz,
        t_s: 0.0,
    };
    // (a) Straight passes: to the right of each line going along it, to its left coming back.
    let mut passes = Vec::new();
    for line in 0..scenario.farm.lines {
        let Some(rope) = sea.farm.rope(line) else {
            continue;
        };
        let (Some(first), Some(last)) = (rope.points.first(), rope.points.last()) else {
            continue;
        };
        let (a, b) = ([first.north_m, first.east_m], [last.north_m, last.east_m]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-9);
        let dir = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        let right = [-dir[1], dir[0]];
        for side in [Side::Starboard, Side::Port] {
            let off = match side {
                Side::Starboard => o.standoff_m,
                Side::Port => -o.standoff_m,
            };
            let at = |p: [f64; 2], s: f64| {
                [
                    p[0] + s * dir[0] + off * right[0],
                    p[1] + s * dir[1] + off * right[1],
                ]
            };
            let (from, to) = (at(a, -o.lead_m), at(b, o.lead_m));
            let leg = if side == Side::Starboard {
                (from, to)
            } else {
                (to, from)
            };
            let mut perception = Perception::new(o.pipeline.clone());
            let mut tally = RopeTally::default();
            sea.fly(
                &mut perception,
                leg,
                o.line_depth_m,
                o.line_speed_mps,
                o.nav_offset_m,
                |farm, p| tally.add(farm, p, o, view_m),
            )?;
            passes.push(tally.score(line, side));
        }
    }
    // (b) One circuit round the prior farm, then the buoy map.
    let mut perception = Perception::new(o.pipeline.clone());
    let corners = survey_circuit(scenario, o.survey_margin_m);
    let mut pings = 0;
    for w in corners.windows(2) {
        pings += sea.fly(
            &mut perception,
            (w[0], w[1]),
            o.survey_depth_m,
            o.survey_speed_mps,
            o.nav_offset_m,
            |_, _| {},
        )?;
    }
    let expected = scenario.farm.lines * scenario.farm.buoys_per_line;
    let mixture = perception.buoy_map(expected.max(1))?;
    let prior_heading = (scenario.farm.heading_deg + scenario.prior.heading_error_deg).to_radians();
    let lines = farm_lines(
        &mixture,
        prior_heading,
        o.heading_tolerance_rad,
        scenario.farm.lines,
    )
    .ok();
    let circuit = score_circuit(&sea.farm, &perception, &mixture, lines.as_ref(), o, pings);
    Ok(Evaluation {
        scenario: scenario.name.clone(),
        seed: o.seed,
        nav_offset_m: o.nav_offset_m,
        passes,
        circuit,
    })
}

fn score_circuit(
    farm: &Farm,
    perception: &Perception,
    mixture: &Mixture,
    lines: Option<&FarmMapFit>,
    o: &EvaluateOptions,
    pings: usize,
) -> CircuitScore {
    let present: Vec<_> = farm.buoys.iter().filter(|b| b.present).collect();
    let truth: Vec<[f64; 2]> = present.iter().map(|b| [b.north_m, b.east_m]).collect();
    // Mapped positions in the true frame (the navigation error removed).
    let mapped: Vec<[f64; 2]> = mixture
        .components
        .iter()
        .map(|c| [c.mean[0] - o.nav_offset_m[0], c.mean[1] - o.nav_offset_m[1]])
        .collect();
    let matched = match_buoys(&truth, &mapped, o.buoy_match_m);
    let dets: Vec<[f64; 2]> = perception
        .buoy_detections()
        .iter()
        .map(|d| [d[0] - o.nav_offset_m[0], d[1] - o.nav_offset_m[1]])
        .collect();
    let near =
        |t: &[f64; 2], d: &[f64; 2]| (t[0] - d[0]).hypot(t[1] - d[1]) <= BUOY_DETECTION_RADIUS_M;
    let buoys: Vec<BuoyScore> = present
        .iter()
        .zip(&truth)
        .zip(&matched)
        .map(|((b, t), m)| BuoyScore {
            id: b.id,
            line: b.line,
            detections: dets.iter().filter(|d| near(t, d)).count(),
            error_m: *m,
        })
        .collect();
    let hits: Vec<f64> = matched.iter().flatten().copied().collect();
    let line_offset_errors_m = lines
        .map(|f| {
            f.lines
                .iter()
                .map(|l| {
                    let mid = [
                        0.5 * (l.start[0] + l.end[0]) - o.nav_offset_m[0],
                        0.5 * (l.start[1] + l.end[1]) - o.nav_offset_m[1],
                    ];
                    farm.ropes
                        .iter()
                        .map(|r| r.offset(mid[0], mid[1]).1.abs())
                        .fold(f64::INFINITY, f64::min)
                })
                .collect()
        })
        .unwrap_or_default();
    CircuitScore {
        margin_m: o.survey_margin_m,
        depth_m: o.survey_depth_m,
        speed_mps: o.survey_speed_mps,
        pings,
        buoy_detections: dets.len(),
        buoy_detections_on_buoys: dets
            .iter()
            .filter(|d| truth.iter().any(|t| near(t, d)))
            .count(),
        buoys_true: truth.len(),
        buoys_mapped: mapped.len(),
        buoys_matched: hits.len(),
        spurious: mapped.len() - hits.len(),
        buoy_rmse_m: (!hits.is_empty())
            .then(|| (hits.iter().map(|d| d * d).sum::<f64>() / hits.len() as f64).sqrt()),
        lines_fitted: lines.map_or(0, |f| f.lines.len()),
        line_offset_errors_m,
        buoys,
    }
}

fn side_name(side: Side) -> &'static str {
    match side {
        Side::Port => "port",
        Side::Starboard => "starboard",
    }
}

fn opt_m(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.2} m"))
}

/// The evaluation as a short human-readable report.
pub fn render_text(e: &Evaluation) -> String {
    let mut s = format!(
        "scenario {} seed {} nav offset ({:.1}, {:.1}) m\n",
        e.scenario, e.seed, e.nav_offset_m[0], e.nav_offset_m[1]
    );
    s.push_str("pass                 pings in-view  dets    TP  precision  recall  rms err\n");
    for p in &e.passes {
        s.push_str(&format!(
            "line {} {:<10} {:>9} {:>7} {:>5} {:>5}  {:>9.3} {:>7.3}  {}\n",
            p.line,
            side_name(p.side),
            p.pings,
            p.rope_in_view,
            p.detections,
            p.true_positives,
            p.precision,
            p.recall,
            opt_m(p.rms_error_m)
        ));
    }
    s.push_str(&format!(
        "all passes: precision {:.3} recall {:.3}\n",
        e.precision(),
        e.recall()
    ));
    let c = &e.circuit;
    s.push_str(&format!(
        "circuit margin {:.1} m depth {:.1} m speed {:.2} m/s: {} pings, {} buoy detections ({} on buoys)\n",
        c.margin_m, c.depth_m, c.speed_mps, c.pings, c.buoy_detections, c.buoy_detections_on_buoys
    ));
    s.push_str(&format!(
        "buoys: {} true, {} mapped, {} matched, {} spurious, RMSE {}; lines fitted {} (midpoint offsets {})\n",
        c.buoys_true,
        c.buoys_mapped,
        c.buoys_matched,
        c.spurious,
        opt_m(c.buoy_rmse_m),
        c.lines_fitted,
        c.line_offset_errors_m
            .iter()
            .map(|v| format!("{v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    for b in &c.buoys {
        s.push_str(&format!(
            "  buoy {} (line {}): {} detections, error {}\n",
            b.id,
            b.line,
            b.detections,
            opt_m(b.error_m)
        ));
    }
    s
}
