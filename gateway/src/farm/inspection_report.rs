//! The report of one visit to a farm: what each line side was inspected and where it was not,
//! each buoy against the prior and the previous visit, ropes missing or sagging, and who flew
//! what with which plans. Made from the visit's farm maps; served as JSON, as GeoJSON
//! ([`geojson`]) and as a printable page, and kept per visit in the store. Pure.

use protocol::geo::LocalFrame;
use protocol::{FarmMap, FarmPrior};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::fusion::FusedFarmMap;
use super::line_report::{line_reports, LineReport};
use super::report::{buoy_report, BuoyReport, VisitChange};

/// A visit counts as the previous one of this farm when its prior's centre lies this close, m.
pub const SAME_FARM_M: f64 = 50.0;

/// One plan revision a vehicle flew on the visit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PlanRevision {
    pub plan_id: String,
    pub revision: i64,
    pub hash: String,
    pub accepted_unix_s: f64,
    /// Who had it sent, from the audit trail's `issued_by`.
    pub issued_by: String,
    /// Layout indices of its lines.
    pub lines: Vec<usize>,
}

/// One vehicle's part in the visit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct VehicleVisit {
    pub vehicle_id: String,
    pub plans: Vec<PlanRevision>,
    /// Its first plan's acceptance and its last map of the visit, s since the epoch.
    pub from_unix_s: Option<f64>,
    pub to_unix_s: Option<f64>,
    /// Why the fleet inspection gave it up, or that its solo mission aborted.
    pub lost: Option<String>,
}

/// The report of one visit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct InspectionReport {
    /// The visit: the fleet inspection's id, or `{vehicle}-{plan}-r{revision}` for an
    /// inspection one vehicle flew alone.
    pub id: String,
    pub made_unix_s: f64,
    /// The visit's state when the report was made (`completed`, `stopped`, `aborted` for a
    /// solo inspection's, or `running` for a fleet inspection's report made while it flies).
    pub state: String,
    /// Kept in the store (the visit has ended); else made afresh on each request.
    pub kept: bool,
    pub farm: FarmPrior,
    /// The visit compared with, the newest earlier kept visit of a farm whose centre lies
    /// within [`SAME_FARM_M`].
    pub previous_visit: Option<String>,
    pub vehicles: Vec<VehicleVisit>,
    pub lines: Vec<LineReport>,
    pub lines_inspected: usize,
    /// Every uncovered stretch of every side together, m.
    pub uncovered_m: f64,
    pub buoys: BuoyReport,
    /// The fused map the buoys were judged on.
    pub map: FusedFarmMap,
}

/// What a report is made from.
pub struct VisitInput<'a> {
    pub id: &'a str,
    pub made_unix_s: f64,
    pub state: &'a str,
    pub kept: bool,
    pub farm: &'a FarmPrior,
    /// The prior's frame ([`crate::fleet_inspection::offer::farm_frame`]).
    pub frame: &'a LocalFrame,
    pub vehicles: Vec<VehicleVisit>,
    /// Every farm map of the visit (each vehicle's last map of each of its plans).
    pub maps: &'a [FarmMap],
    /// The visit's fused map.
    pub fused: FusedFarmMap,
    /// The previous visit's id and fused map.
    pub previous: Option<(&'a str, &'a FusedFarmMap)>,
}

/// The report of a visit.
pub fn inspection_report(input: VisitInput<'_>) -> InspectionReport {
    let lines = line_reports(input.farm.lines, input.farm.line_length_m, input.maps);
    let buoys = buoy_report(
        &input.fused,
        input.farm,
        input.previous.map(|(_, map)| map),
        input.frame,
    );
    InspectionReport {
        id: input.id.to_string(),
        made_unix_s: input.made_unix_s,
        state: input.state.to_string(),
        kept: input.kept,
        farm: input.farm.clone(),
        previous_visit: input.previous.map(|(id, _)| id.to_string()),
        vehicles: input.vehicles,
        lines_inspected: lines.iter().filter(|l| l.inspected).count(),
        uncovered_m: lines
            .iter()
            .flat_map(|l| &l.sides)
            .flat_map(|s| &s.uncovered_m)
            .map(|s| s[1] - s[0])
            // An empty sum is -0.0; the report says 0.
            .sum::<f64>()
            + 0.0,
        lines,
        buoys,
        map: input.fused,
    }
}

/// Whether a report of `prior` is of the same farm as `other`.
pub fn same_farm(prior: &FarmPrior, other: &FarmPrior) -> bool {
    let frame = LocalFrame::new(prior.center_lat, prior.center_lon);
    let (n, e) = frame.to_local(other.center_lat, other.center_lon);
    n.hypot(e) <= SAME_FARM_M
}

/// The report as a GeoJSON FeatureCollection: the fused buoys (with their change since the
/// previous visit), buoys removed since then and prior buoys not found, the lines, and each
/// uncovered stretch and stretch of rope not seen as a line on the farm. Stretches are laid on
/// the fused line of their index (else the prior's), from its end nearest the prior's start.
pub fn geojson(report: &InspectionReport) -> Value {
    let frame = LocalFrame::new(report.farm.center_lat, report.farm.center_lon);
    let prior_lines = report.farm.layout(&frame);
    let point = |n: f64, e: f64| {
        let (lat, lon) = frame.to_geo(n, e);
        json!({"type": "Point", "coordinates": [lon, lat]})
    };
    let mut features = Vec::new();

    for b in &report.map.buoys {
        let change = report.buoys.since_previous.iter().find_map(|c| match c {
            VisitChange::Seen {
                buoy,
                moved_m,
                moved_std_m,
                moved,
                ..
            } if *buoy == b.estimate.id => Some(json!({
                "status": if *moved { "moved" } else { "seen" },
                "moved_m": moved_m, "moved_std_m": moved_std_m,
            })),
            VisitChange::New { buoy } if *buoy == b.estimate.id => Some(json!({"status": "new"})),
            _ => None,
        });
        let mut properties = json!({
            "kind": "buoy", "buoy": b.estimate.id, "detections": b.estimate.count,
            "vehicles": b.sources.iter().map(|s| s.vehicle_id.clone()).collect::<Vec<_>>(),
            "status": "seen",
        });
        if let (Some(Value::Object(change)), Value::Object(p)) = (change, &mut properties) {
            p.extend(change);
        }
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [b.estimate.lon, b.estimate.lat]},
            "properties": properties,
        }));
    }
    for c in &report.buoys.since_previous {
        if let VisitChange::Removed {
            previous_buoy,
            north_m,
            east_m,
        } = c
        {
            features.push(json!({
                "type": "Feature", "geometry": point(*north_m, *east_m),
                "properties": {"kind": "buoy", "status": "removed", "previous_buoy": previous_buoy},
            }));
        }
    }
    for f in report.buoys.prior.iter().filter(|f| f.found.is_none()) {
        features.push(json!({
            "type": "Feature", "geometry": point(f.prior_north_m, f.prior_east_m),
            "properties": {"kind": "prior_buoy", "status": "missing", "line": f.line, "index": f.index},
        }));
    }
    for line in &report.lines {
        let Some(prior) = prior_lines.get(line.line) else {
            continue;
        };
        let (start, end) = line_ends(report, line.line, prior.start_ne_m, prior.end_ne_m, &frame);
        let at = |s: f64| {
            let t = s / line.length_m.max(1e-9);
            let (n, e) = (
                start.0 + t * (end.0 - start.0),
                start.1 + t * (end.1 - start.1),
            );
            let (lat, lon) = frame.to_geo(n, e);
            [lon, lat]
        };
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": [at(0.0), at(line.length_m)]},
            "properties": {
                "kind": "line", "line": line.line, "inspected": line.inspected,
                "port_share": line.sides.first().map(|s| s.inspected_share),
                "starboard_share": line.sides.get(1).map(|s| s.inspected_share),
                "bow_m": line.bow_m, "sagging": line.sagging,
            },
        }));
        for side in &line.sides {
            for s in &side.uncovered_m {
                features.push(json!({
                    "type": "Feature",
                    "geometry": {"type": "LineString", "coordinates": [at(s[0]), at(s[1])]},
                    "properties": {"kind": "uncovered", "line": line.line, "side": side.side,
                        "from_m": s[0], "to_m": s[1], "length_m": s[1] - s[0]},
                }));
            }
        }
        for s in &line.rope_not_seen_m {
            features.push(json!({
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": [at(s[0]), at(s[1])]},
                "properties": {"kind": "rope_not_seen", "line": line.line,
                    "from_m": s[0], "to_m": s[1], "length_m": s[1] - s[0]},
            }));
        }
    }
    json!({"type": "FeatureCollection", "features": features})
}

/// The ends of line `index` on the fused map (the fused line most of whose sources carry that
/// index), the one nearest the prior's start first; the prior's ends when none.
fn line_ends(
    report: &InspectionReport,
    index: usize,
    prior_start: (f64, f64),
    prior_end: (f64, f64),
    frame: &LocalFrame,
) -> ((f64, f64), (f64, f64)) {
    let fused = report
        .map
        .lines
        .iter()
        .filter(|l| !l.sources.is_empty())
        .max_by_key(|l| l.sources.iter().filter(|s| s.id == index).count())
        .filter(|l| 2 * l.sources.iter().filter(|s| s.id == index).count() > l.sources.len());
    let Some(line) = fused else {
        return (prior_start, prior_end);
    };
    let a = frame.to_local(line.estimate.start.lat, line.estimate.start.lon);
    let b = frame.to_local(line.estimate.end.lat, line.estimate.end.lon);
    let d = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).hypot(p.1 - q.1);
    if d(a, prior_start) <= d(b, prior_start) {
        (a, b)
    } else {
        (b, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::farm::fusion::fuse;
    use protocol::{BuoyEstimate, Side, SideCoverage};

    fn prior() -> FarmPrior {
        FarmPrior {
            center_lat: 58.250833,
            center_lon: 11.450283,
            heading_deg: 0.0,
            lines: 2,
            line_length_m: 40.0,
            spacing_m: 10.0,
            buoys_per_line: 3,
            rope_depth_m: 2.0,
        }
    }

    fn map_of(prior: &FarmPrior, frame: &LocalFrame, skip: usize) -> FarmMap {
        let buoys = prior
            .layout(frame)
            .iter()
            .flat_map(|l| l.buoys_ne_m.clone())
            .enumerate()
            .filter(|(k, _)| *k != skip)
            .map(|(id, (n, e))| {
                let (lat, lon) = frame.to_geo(n, e);
                BuoyEstimate {
                    id,
                    lat,
                    lon,
                    north_m: n,
                    east_m: e,
                    cov_ne_m2: [[0.04, 0.0], [0.0, 0.04]],
                    count: 4,
                    last_seen_unix_s: None,
                }
            })
            .collect();
        let side = |line, side| SideCoverage {
            line,
            side,
            length_m: 40.0,
            seen_m: vec![[0.0, 18.0], [25.0, 40.0]],
            passed: true,
            bow_m: Some(0.4),
        };
        FarmMap {
            vehicle_id: "sim-1".into(),
            buoys,
            coverage: vec![side(0, Side::Port), side(0, Side::Starboard)],
            ..FarmMap::default()
        }
    }

    #[test]
    fn a_report_names_the_gaps_the_missing_buoy_and_lays_them_on_the_map() {
        let prior = prior();
        let frame = LocalFrame::new(prior.center_lat, prior.center_lon);
        let maps = [map_of(&prior, &frame, 4)];
        let report = inspection_report(VisitInput {
            id: "visit-1",
            made_unix_s: 10.0,
            state: "completed",
            kept: true,
            farm: &prior,
            frame: &frame,
            vehicles: Vec::new(),
            maps: &maps,
            fused: fuse(&maps, &frame),
            previous: None,
        });
        assert_eq!(report.lines.len(), 2);
        assert_eq!(report.lines[0].sides[0].uncovered_m, vec![[18.0, 25.0]]);
        assert_eq!(
            report.lines_inspected, 0,
            "line 0 has a 7 m gap, line 1 was not passed"
        );
        // Line 0's two 7 m gaps and line 1's two sides (36 m judged each).
        assert!((report.uncovered_m - (7.0 + 7.0 + 36.0 + 36.0)).abs() < 1e-9);
        assert!(!report.lines[0].rope_not_seen_m.is_empty());
        assert_eq!((report.buoys.found, report.buoys.missing), (5, 1));

        let features = geojson(&report)["features"].as_array().cloned().unwrap();
        let of_kind = |k: &str| {
            features
                .iter()
                .filter(|f| f["properties"]["kind"] == k)
                .count()
        };
        assert_eq!(of_kind("buoy"), 5);
        assert_eq!(of_kind("prior_buoy"), 1);
        assert_eq!(of_kind("line"), 2);
        assert_eq!(of_kind("uncovered"), 4);
        assert_eq!(of_kind("rope_not_seen"), 1);
        // The gap lies on line 0 (the western one) 18-25 m north of its start.
        let gap = features
            .iter()
            .find(|f| f["properties"]["kind"] == "uncovered" && f["properties"]["line"] == 0)
            .unwrap();
        let [lon0, lat0] = [
            gap["geometry"]["coordinates"][0][0].as_f64().unwrap(),
            gap["geometry"]["coordinates"][0][1].as_f64().unwrap(),
        ];
        let (n, e) = frame.to_local(lat0, lon0);
        assert!(
            (n - (-20.0 + 18.0)).abs() < 0.01 && (e + 5.0).abs() < 0.01,
            "{n} {e}"
        );
    }

    #[test]
    fn a_farm_is_the_same_within_fifty_metres_of_its_centre() {
        let a = prior();
        let mut b = prior();
        b.center_lat += 30.0 / 111_000.0;
        assert!(same_farm(&a, &b));
        b.center_lat += 40.0 / 111_000.0;
        assert!(!same_farm(&a, &b));
    }
}
