//! What a vehicle has mapped, as Neptus draws it: each buoy a MapFeature POI and each farm line a
//! MapFeature LINE, carried in CcuEvent MAP_FEATURE_ADDED (a plain Map is ignored by the console).
//! Pure conversion; deciding when to send is the bridge's job.

use imc::{CcuEvent, CcuEventType, FeatureType, MapFeature, MapPoint};
use protocol::FarmMap;

/// Buoys are drawn orange, lines yellow (easy to tell from Neptus's own blue plan lines).
const BUOY_RGB: (u8, u8, u8) = (255, 140, 0);
const LINE_RGB: (u8, u8, u8) = (255, 220, 0);
/// Depth of a mapped feature shown to Neptus (`alt` of MapPoint): buoys float at the surface.
const SURFACE_ALT_M: f32 = 0.0;

/// A feature's id: unique per vehicle so two vehicles' maps do not overwrite each other.
pub fn buoy_feature_id(vehicle_id: &str, buoy: usize) -> String {
    format!("{vehicle_id}-buoy-{buoy}")
}

/// A line's feature id.
pub fn line_feature_id(vehicle_id: &str, line: usize) -> String {
    format!("{vehicle_id}-line-{line}")
}

fn point(lat_deg: f64, lon_deg: f64) -> MapPoint {
    MapPoint {
        lat: lat_deg.to_radians(),
        lon: lon_deg.to_radians(),
        alt: SURFACE_ALT_M,
    }
}

fn event(feature: MapFeature) -> CcuEvent {
    CcuEvent {
        r#type: CcuEventType::MAP_FEATURE_ADDED,
        id: feature.id.clone(),
        arg: Some(Box::new(feature.into())),
    }
}

/// Every buoy and line of `map` as a MAP_FEATURE_ADDED event, buoys first, each keyed by its id.
pub fn map_events(map: &FarmMap) -> Vec<CcuEvent> {
    let buoys = map.buoys.iter().map(|b| MapFeature {
        id: buoy_feature_id(&map.vehicle_id, b.id),
        feature_type: FeatureType::POI,
        rgb_red: BUOY_RGB.0,
        rgb_green: BUOY_RGB.1,
        rgb_blue: BUOY_RGB.2,
        feature: vec![point(b.lat, b.lon)],
    });
    let lines = map.lines.iter().map(|l| MapFeature {
        id: line_feature_id(&map.vehicle_id, l.id),
        feature_type: FeatureType::LINE,
        rgb_red: LINE_RGB.0,
        rgb_green: LINE_RGB.1,
        rgb_blue: LINE_RGB.2,
        feature: vec![point(l.start.lat, l.start.lon), point(l.end.lat, l.end.lon)],
    });
    buoys.chain(lines).map(event).collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use protocol::{BuoyEstimate, LineEstimate};

    pub(crate) fn farm(vehicle: &str, buoy_lat: f64) -> FarmMap {
        let end = |lat: f64| protocol::MapPoint {
            lat,
            lon: 11.45,
            north_m: 0.0,
            east_m: 0.0,
        };
        FarmMap {
            vehicle_id: vehicle.into(),
            time_unix_s: 0.0,
            buoys: vec![BuoyEstimate {
                id: 3,
                lat: buoy_lat,
                lon: 11.45,
                north_m: 0.0,
                east_m: 0.0,
                cov_ne_m2: [[0.1, 0.0], [0.0, 0.1]],
                count: 9,
                last_seen_unix_s: None,
            }],
            lines: vec![LineEstimate {
                id: 0,
                start: end(58.25),
                end: end(58.251),
                heading_deg: 0.0,
                lateral_std_m: 0.3,
                buoy_ids: vec![3],
            }],
            rope_fit: None,
            coverage: Vec::new(),
        }
    }

    #[test]
    fn buoys_are_pois_and_lines_are_two_point_lines() {
        let events = map_events(&farm("sim-1", 58.25));
        assert_eq!(events.len(), 2);
        assert!(events
            .iter()
            .all(|e| e.r#type == CcuEventType::MAP_FEATURE_ADDED));
        let feature = |e: &CcuEvent| match e.arg.as_deref() {
            Some(imc::Message::MapFeature(f)) => f.clone(),
            other => panic!("not a MapFeature: {other:?}"),
        };
        let buoy = feature(&events[0]);
        assert_eq!(
            (buoy.id.as_str(), buoy.feature_type),
            ("sim-1-buoy-3", FeatureType::POI)
        );
        assert!((buoy.feature[0].lat - 58.25_f64.to_radians()).abs() < 1e-12);
        let line = feature(&events[1]);
        assert_eq!(
            (line.feature_type, line.feature.len()),
            (FeatureType::LINE, 2)
        );
        assert_eq!(events[1].id, "sim-1-line-0");
    }
}
