//! Sidescan perception: the per-ping change-point detector the vehicle runs, the waterfall tracker
//! for real pings (seabed and rope followed as tracks in range across pings, buoys as blobs),
//! detection to position, buoy clustering, rope RANSAC, farm map.
//!
//! Plain synchronous functions of their inputs: no clock, IO or threads. Ground truth never enters
//! the pipeline; pings come from the [`hardware::Hardware`] stream and poses from the
//! navigation filter. Scoring against the simulator's truth lives outside this crate.

pub mod buoy_blob;
pub mod changepoint;
pub mod detector;
pub mod error;
pub mod farm_map;
pub mod fixed_lag;
pub mod metrics;
pub mod pipeline;
pub mod projection;
pub mod robust;
pub mod rope;
pub mod rope_range;
pub mod seabed;
pub mod synth;
pub mod tracker;
pub mod vbgmm;

pub use changepoint::{window_breakpoints, window_changepoint, ChangepointWorkspace};
pub use detector::{Detection, DetectionKind, PingDetections, SidescanConfig, SidescanDetector};
pub use error::PerceptionError;
pub use farm_map::{farm_circuit, FarmLine, FarmMap, FarmMapFit, MapBuoy};
pub use pipeline::{farm_lines, map_message, LocatedDetection, Perception, PipelineConfig};
pub use projection::project;
pub use rope::{offset_path, ransac_line, OffsetPath, RopeLine, RopeTracker, RopeTrackerConfig};
pub use tracker::{SidescanTracker, TrackedPing, TrackerConfig};
pub use vbgmm::{fit_vbgmm, BuoyClusterer, Component, Mixture, VbgmmConfig};
