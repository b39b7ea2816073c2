//! Tuning of the navigation filter: sensor noise, process noise, gates and initial uncertainty.
//! Plain data with documented defaults; it must never hold state of a running filter.

use serde::{Deserialize, Serialize};

use hardware::GnssReceiver;

/// Chi-square 99.9 % quantile, 1 degree of freedom (innovation gate for compass, depth).
pub const CHI2_999_1DOF: f64 = 10.828;
/// Chi-square 99.9 % quantile, 2 degrees of freedom (GPS gate).
pub const CHI2_999_2DOF: f64 = 13.816;
/// Chi-square 99.9 % quantile, 3 degrees of freedom (DVL gate).
pub const CHI2_999_3DOF: f64 = 16.266;

/// Residual compass deviation after a swing, about 1.5 deg (a small AUV's magnetometer near its
/// motors and battery; assumed, the order of what calibration leaves).
pub const TYPICAL_COMPASS_DEVIATION_RAD: f64 = 0.026;
/// Scale error a DVL's calibration leaves, a few tenths of a percent (assumed typical).
pub const TYPICAL_DVL_SCALE_STD: f64 = 0.003;
/// Smallest sigma believed of an RTK fix, m (a fixed solution is good to a centimetre or two).
pub const RTK_MIN_STD_M: f64 = 0.01;
/// Slow error of a single-frequency GPS receiver, about 1.5 m per axis (assumed typical).
pub const TYPICAL_GPS_WANDER_M: f64 = GnssReceiver::Standalone.wander_m();
/// Its correlation time, about a minute (assumed typical).
pub const TYPICAL_GPS_WANDER_TIME_S: f64 = GnssReceiver::Standalone.wander_time_s();

/// Noise, gates and initial uncertainty of [`crate::nav::Ekf`]. Standard deviations are one sigma.
///
/// Densities (`*_density`) are continuous-time white-noise spectral densities, so the filter's
/// behaviour does not depend on the rate it is stepped at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NavConfig {
    /// Gyro white noise, rad/s/sqrt(Hz) (0.005 rad/s per sample at 50 Hz).
    pub gyro_noise_density: f64,
    /// Random walk of the yaw-gyro bias, rad/s^2/sqrt(Hz).
    pub gyro_bias_walk_density: f64,
    /// Random walk of the horizontal body velocity (u, v), m/s^2/sqrt(Hz): how fast speed may
    /// change unseen. It sets how fast the position covariance grows when the DVL drops out,
    /// and must let the DVL follow a start from rest (0.3-0.5 m/s^2 on SAM): at 0.02 the gate
    /// refused those readings for 2 s and 1.2 m of position were lost.
    pub horizontal_velocity_walk_density: f64,
    /// The same while the estimate is shallower than `gps_max_depth_m`: at the surface the DVL
    /// has no water to look through and the vehicle starts, stops and is pushed by waves
    /// unseen, so only GPS positions tell its speed.
    pub horizontal_velocity_walk_at_surface_density: f64,
    /// Random walk of the vertical body velocity (w), m/s^2/sqrt(Hz): dives and ascents
    /// change it by 0.2 m/s within seconds.
    pub vertical_velocity_walk_density: f64,
    /// Unmodelled position wander, m/sqrt(s) (attitude errors, lever arms).
    pub position_walk_density: f64,
    /// Heading wander when no gyro reading has arrived recently, rad/sqrt(s).
    pub heading_walk_without_gyro_density: f64,
    /// A gyro reading older than this is treated as missing, s.
    pub imu_timeout_s: f64,
    /// Compass noise, rad.
    pub compass_std_rad: f64,
    /// Prior sigma of the compass bias (residual deviation left after a compass swing), rad.
    /// It is a state: GPS fixes around a DVL-aided leg make it observable.
    pub init_compass_bias_std_rad: f64,
    /// The compass bias the filter starts from, rad: what a previous calibration found (see
    /// `Ekf::compass_bias_rad`), with `init_compass_bias_std_rad` as its sigma.
    pub compass_bias_rad: f64,
    /// Random walk of the compass bias, rad/sqrt(s) (keeps the filter willing to re-learn it).
    pub compass_bias_walk_density: f64,
    /// Prior sigma of the DVL's scale error (what its calibration leaves). A state like the
    /// compass bias: fixes around a leg show it as along-track drift.
    pub init_dvl_scale_std: f64,
    /// Random walk of that scale error, 1/sqrt(s) (the speed of sound changes with the water).
    pub dvl_scale_walk_density: f64,
    /// DVL noise per axis, m/s.
    pub dvl_std_mps: f64,
    /// Pressure-depth noise, m.
    pub depth_std_m: f64,
    /// Smallest GPS sigma believed whatever the receiver reports, m.
    pub gps_min_std_m: f64,
    /// Sigma of the receiver's slowly wandering error (multipath, atmosphere), m per axis. It is
    /// a state, so fixes a few seconds apart are not taken as independent; the rest of the
    /// reported sigma is white noise. 0 models the whole sigma as white.
    pub gps_wander_std_m: f64,
    /// Correlation time of that wander (first-order Gauss-Markov), s.
    pub gps_wander_time_s: f64,
    /// GPS fixes are used only while the estimated depth is shallower than this, m.
    pub gps_max_depth_m: f64,
    /// After this many GPS fixes in a row fail the gate the filter re-anchors on the next fix:
    /// persistent disagreement means the filter, not the receiver, is wrong.
    pub gps_reanchor_after: u32,
    /// The same for compass, DVL and depth (readings in a row, 2 s at 5 Hz): a filter that
    /// gates out every reading of a sensor is locked out, not protected, and must let it back in.
    pub reanchor_after: u32,
    /// Innovation gates (squared Mahalanobis distance).
    pub gate_compass: f64,
    pub gate_dvl: f64,
    pub gate_depth: f64,
    pub gate_gps: f64,
    /// Initial uncertainty used when no initial pose (or no covariance) is given.
    pub init_position_std_m: f64,
    pub init_depth_std_m: f64,
    pub init_heading_std_rad: f64,
    pub init_velocity_std_mps: f64,
    pub init_gyro_bias_std_radps: f64,
    /// Longest single prediction step; longer gaps are split, s.
    pub max_predict_step_s: f64,
    /// Readings older than the filter's time by more than this are refused, s.
    pub max_reading_lag_s: f64,
}

impl Default for NavConfig {
    fn default() -> Self {
        Self {
            gyro_noise_density: 7.0e-4,
            gyro_bias_walk_density: 2.0e-5,
            horizontal_velocity_walk_density: 0.05,
            horizontal_velocity_walk_at_surface_density: 0.2,
            vertical_velocity_walk_density: 0.05,
            position_walk_density: 0.002,
            heading_walk_without_gyro_density: 0.05,
            imu_timeout_s: 0.5,
            compass_std_rad: 0.02,
            init_compass_bias_std_rad: TYPICAL_COMPASS_DEVIATION_RAD,
            compass_bias_rad: 0.0,
            compass_bias_walk_density: 2.0e-5,
            init_dvl_scale_std: TYPICAL_DVL_SCALE_STD,
            dvl_scale_walk_density: 1.0e-6,
            dvl_std_mps: 0.01,
            depth_std_m: 0.02,
            gps_min_std_m: 0.5,
            gps_wander_std_m: TYPICAL_GPS_WANDER_M,
            gps_wander_time_s: TYPICAL_GPS_WANDER_TIME_S,
            gps_max_depth_m: 0.5,
            gps_reanchor_after: 5,
            reanchor_after: 10,
            gate_compass: CHI2_999_1DOF,
            gate_dvl: CHI2_999_3DOF,
            gate_depth: CHI2_999_1DOF,
            gate_gps: CHI2_999_2DOF,
            init_position_std_m: 100.0,
            init_depth_std_m: 5.0,
            init_heading_std_rad: std::f64::consts::PI,
            init_velocity_std_mps: 0.5,
            init_gyro_bias_std_radps: 0.01,
            max_predict_step_s: 0.05,
            max_reading_lag_s: 1.0,
        }
    }
}

impl NavConfig {
    /// This configuration for fixes from `receiver`: its wander becomes the wander state's, and
    /// an RTK receiver's centimetre sigma is believed.
    pub fn for_gnss(self, receiver: GnssReceiver) -> Self {
        let min_std_m = match receiver {
            GnssReceiver::Standalone => self.gps_min_std_m,
            GnssReceiver::Rtk => RTK_MIN_STD_M,
        };
        NavConfig {
            gps_min_std_m: min_std_m,
            gps_wander_std_m: receiver.wander_m(),
            gps_wander_time_s: receiver.wander_time_s(),
            ..self
        }
    }
}
