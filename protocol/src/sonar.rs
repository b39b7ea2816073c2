//! What the sidescan shows the shore: a decimated waterfall row on `kelpie/v/{id}/sonar` and the
//! detections the vehicle placed, batched on `kelpie/v/{id}/detections`. Data only.

use serde::{Deserialize, Serialize};

use crate::codec::Message;
use crate::messages::Side;

/// Samples of each side in a waterfall row: enough for a browser strip, a quarter of SAM's 1000.
pub const WATERFALL_SAMPLES: usize = 256;
/// Most detections in one [`Detections`] batch (about 40 kB of JSON).
pub const MAX_DETECTIONS_PER_BATCH: usize = 400;

/// What the sidescan saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum DetectionKind {
    Rope,
    Buoy,
}

/// A detection on a waterfall row: its side and slant range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SonarMark {
    pub side: Side,
    pub range_m: f64,
    pub kind: DetectionKind,
}

/// `kelpie/v/{id}/sonar`: one ping of each side, each [`WATERFALL_SAMPLES`] intensities 0-255
/// from near to far, with what the detector found in them. Droppable: a lost row is nothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SonarFrame {
    pub vehicle_id: String,
    pub time_unix_s: f64,
    /// Slant range the samples cover, m.
    pub range_m: f64,
    pub port: Vec<u8>,
    pub starboard: Vec<u8>,
    pub detections: Vec<SonarMark>,
}

impl Message for SonarFrame {
    const KIND: &'static str = "sonar";
}

/// One detection placed in the local frame through the vehicle's estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RawDetection {
    pub kind: DetectionKind,
    pub side: Side,
    pub lat: f64,
    pub lon: f64,
    pub north_m: f64,
    pub east_m: f64,
    pub time_unix_s: f64,
}

/// `kelpie/v/{id}/detections`: the detections since the last batch, at most
/// [`MAX_DETECTIONS_PER_BATCH`]. Numbered like the events (`replay`): a shore that was away
/// asks for the batches it missed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Detections {
    pub vehicle_id: String,
    pub time_unix_s: f64,
    pub detections: Vec<RawDetection>,
}

impl Message for Detections {
    const KIND: &'static str = "detections";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode};

    #[test]
    fn a_frame_and_a_batch_round_trip_in_the_page_shape() {
        let frame = SonarFrame {
            vehicle_id: "v".into(),
            time_unix_s: 1.5,
            range_m: 40.0,
            port: vec![0, 255],
            starboard: vec![7, 9],
            detections: vec![SonarMark {
                side: Side::Port,
                range_m: 5.0,
                kind: DetectionKind::Rope,
            }],
        };
        let json = serde_json::to_value(&frame).expect("json");
        assert_eq!(json["detections"][0]["kind"], "rope");
        assert_eq!(json["port"][1], 255);
        assert_eq!(decode::<SonarFrame>(&encode(&frame)), Ok(frame));
        let batch = Detections {
            vehicle_id: "v".into(),
            time_unix_s: 2.0,
            detections: vec![RawDetection {
                kind: DetectionKind::Buoy,
                side: Side::Starboard,
                lat: 58.0,
                lon: 11.0,
                north_m: 1.0,
                east_m: 2.0,
                time_unix_s: 1.9,
            }],
        };
        assert_eq!(decode::<Detections>(&encode(&batch)), Ok(batch));
    }
}
