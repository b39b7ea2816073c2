//! Map messages for the console: MapFeature (+ MapPoint) and CcuEvent.
//! Field order and types exactly as imc.md lists them; no behaviour beyond the wire layout.

use super::Message;

imc_message! {
    /// One point of a map feature.
    MapPoint = 604 {
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// m
        alt: f32,
    }
}

imc_enum! {
    /// MapFeature.feature_type.
    FeatureType(u8) {
        POI = 0, FILLEDPOLY = 1, CONTOUREDPOLY = 2, LINE = 3, TRANSPONDER = 4, STARTLOC = 5, HOMEREF = 6,
    }
}

imc_message! {
    /// A named map feature (a buoy as a POI, a line, a polygon).
    MapFeature = 603 {
        id: String,
        feature_type: FeatureType,
        rgb_red: u8,
        rgb_green: u8,
        rgb_blue: u8,
        feature: Vec<MapPoint>,
    }
}

imc_enum! {
    /// CcuEvent.type (values from IMC.xml 5.4.31).
    CcuEventType(u8) {
        LOG_ENTRY = 1, PLAN_ADDED = 2, PLAN_REMOVED = 3, PLAN_CHANGED = 4, MAP_FEATURE_ADDED = 5,
        MAP_FEATURE_REMOVED = 6, MAP_FEATURE_CHANGED = 7, TELEOPERATION_STARTED = 8,
        TELEOPERATION_ENDED = 9,
    }
}

imc_message! {
    /// A console event; MAP_FEATURE_ADDED with a MapFeature puts a marker on Neptus's map.
    CcuEvent = 606 {
        r#type: CcuEventType,
        id: String,
        arg: Option<Box<Message>>,
    }
}
