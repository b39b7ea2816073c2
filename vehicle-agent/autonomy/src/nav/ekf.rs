//! The dead-reckoning EKF: predicts with gyro rates and attitude, corrects with compass, DVL,
//! pressure depth and surface GPS, gating outliers by their Mahalanobis distance.
//! It never panics on a reading and never lets a rejected reading touch the state.

use nalgebra::{SMatrix, SVector};
use protocol::geo::LocalFrame;

use super::config::NavConfig;
use super::model::{
    self, MotionInputs, StateMatrix, StateVector, BIAS_C, BIAS_R, D, DVL_SCALE, E, GPS_E, GPS_N, N,
    PSI, STATE_DIM, U, V, W,
};
use hardware::pose::{wrap_angle, PoseEstimate};
use hardware::{SensorKind, SensorReading, Stamped};

/// Shortest prediction step a configuration may ask for, s (guards against a zero step).
const MIN_PREDICT_STEP_S: f64 = 1e-3;
/// Sigma assumed for a GPS fix that reports a non-finite accuracy, m (an unaided fix).
const GPS_UNKNOWN_STD_M: f64 = 10.0;
/// The surface's fast velocity walk needs a GPS fix within this, s (fixes come at 1 Hz).
const GPS_FRESH_S: f64 = 3.0;

/// Why a reading could not be used at all (as opposed to being gated as an outlier).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavError {
    /// A field of a reading was NaN or infinite.
    #[error("{sensor:?} reading has a non-finite {field}")]
    NonFinite {
        sensor: SensorKind,
        field: &'static str,
    },
    /// The reading's time stamp is further behind the filter than it accepts.
    #[error("{sensor:?} reading at t={t_s} s is {lag_s} s older than the filter")]
    Stale {
        sensor: SensorKind,
        t_s: f64,
        lag_s: f64,
    },
    /// A GPS fix's latitude/longitude is outside the valid range.
    #[error("GPS fix lat={lat}, lon={lon} is not a valid position")]
    BadGpsPosition { lat: f64, lon: f64 },
}

/// What the filter did with a reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applied {
    /// The reading corrected (or, for the IMU, drives) the estimate.
    Fused,
    /// The filter does not use this sensor (or this reading, e.g. GPS under water).
    Ignored,
    /// The innovation failed its gate: treated as an outlier.
    Gated,
}

/// Count of readings rejected by each gate since the filter started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RejectCounts {
    pub compass: u64,
    pub dvl: u64,
    pub depth: u64,
    pub gps: u64,
}

impl RejectCounts {
    /// Total gated readings.
    pub fn total(&self) -> u64 {
        self.compass + self.dvl + self.depth + self.gps
    }
}

/// Extended Kalman filter over `[north, east, depth, heading, u, v, w, yaw-gyro bias, compass
/// bias, GPS error north, GPS error east]`.
#[derive(Debug, Clone)]
pub struct Ekf {
    config: NavConfig,
    origin: LocalFrame,
    t_s: f64,
    x: StateVector,
    p: StateMatrix,
    inputs: MotionInputs,
    last_imu_t_s: Option<f64>,
    /// When a GPS fix last arrived at the surface, s.
    last_gps_t_s: Option<f64>,
    /// Whether the propellers drive the vehicle (see [`Ekf::set_propelled`]).
    propelled: bool,
    altitude_m: Option<f64>,
    rejected: RejectCounts,
    /// Gated readings in a row per sensor: compass, DVL, depth, GPS.
    in_row: [u32; 4],
    reanchors: u64,
}

/// Index of a corrected sensor in the rejection bookkeeping.
#[derive(Debug, Clone, Copy)]
enum Corrected {
    Compass = 0,
    Dvl = 1,
    Depth = 2,
    Gps = 3,
}

impl Ekf {
    /// A filter in the local frame `origin`, starting from `initial` (its covariance where given)
    /// or, without one, at the origin with the config's large initial uncertainty.
    pub fn new(config: NavConfig, origin: LocalFrame, initial: Option<PoseEstimate>) -> Self {
        let mut x = StateVector::zeros();
        let mut p = StateMatrix::zeros();
        let pos_var = config.init_position_std_m.powi(2);
        p[(N, N)] = pos_var;
        p[(E, E)] = pos_var;
        p[(D, D)] = config.init_depth_std_m.powi(2);
        p[(PSI, PSI)] = config.init_heading_std_rad.powi(2);
        for i in [U, V, W] {
            p[(i, i)] = config.init_velocity_std_mps.powi(2);
        }
        p[(BIAS_R, BIAS_R)] = config.init_gyro_bias_std_radps.powi(2);
        p[(BIAS_C, BIAS_C)] = config.init_compass_bias_std_rad.powi(2);
        if config.compass_bias_rad.is_finite() {
            x[BIAS_C] = config.compass_bias_rad;
        }
        let wander_var = config.gps_wander_std_m.powi(2);
        p[(GPS_N, GPS_N)] = wander_var;
        p[(GPS_E, GPS_E)] = wander_var;
        p[(DVL_SCALE, DVL_SCALE)] = config.init_dvl_scale_std.powi(2);
        let mut t_s = 0.0;
        let mut inputs = MotionInputs::default();
        let mut altitude_m = None;
        if let Some(pose) = initial {
            t_s = pose.t_s;
            x[N] = pose.north_m;
            x[E] = pose.east_m;
            x[D] = pose.depth_m;
            x[PSI] = wrap_angle(pose.heading_rad);
            x[U] = pose.u_mps;
            x[V] = pose.v_mps;
            x[W] = pose.w_mps;
            inputs.roll_rad = pose.roll_rad;
            inputs.pitch_rad = pose.pitch_rad;
            altitude_m = pose.altitude_m;
            let c = pose.cov_ne_m2;
            if c[0][0] > 0.0 && c[1][1] > 0.0 && c[0][1].is_finite() {
                p[(N, N)] = c[0][0];
                p[(E, E)] = c[1][1];
                p[(N, E)] = c[0][1];
                p[(E, N)] = c[0][1];
            }
            if pose.heading_var_rad2 > 0.0 {
                p[(PSI, PSI)] = pose.heading_var_rad2;
            }
        }
        Self {
            config,
            origin,
            t_s,
            x,
            p,
            inputs,
            last_imu_t_s: None,
            last_gps_t_s: None,
            propelled: false,
            altitude_m,
            rejected: RejectCounts::default(),
            in_row: [0; 4],
            reanchors: 0,
        }
    }

    /// The filter's time, s.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// The state vector `[n, e, d, psi, u, v, w, b_r, b_c, g_n, g_e]` (see `nav::model`).
    pub fn state(&self) -> StateVector {
        self.x
    }

    /// The full state covariance.
    pub fn covariance(&self) -> StateMatrix {
        self.p
    }

    /// The estimated compass bias (compass reading minus true heading), rad. Subtracting it is
    /// what makes dead reckoning hold 1 % of distance; it is learnt from GPS fixes around
    /// DVL-aided legs (see `compass_bias_std_rad`).
    pub fn compass_bias_rad(&self) -> f64 {
        self.x[BIAS_C]
    }

    /// One-sigma uncertainty of [`Ekf::compass_bias_rad`], rad: a mission may wait for it to
    /// fall below what its cross-track budget allows before it leaves the surface for good.
    pub fn compass_bias_std_rad(&self) -> f64 {
        self.p[(BIAS_C, BIAS_C)].max(0.0).sqrt()
    }

    /// Readings rejected by the gates so far.
    pub fn rejected(&self) -> RejectCounts {
        self.rejected
    }

    /// How many times a sensor the gate kept refusing was let back in (re-anchoring the
    /// states it measures).
    pub fn reanchors(&self) -> u64 {
        self.reanchors
    }

    /// The configuration in use.
    pub fn config(&self) -> &NavConfig {
        &self.config
    }

    /// Advance the estimate to `t_s` with the latest gyro rates (no-op for times in the past).
    pub fn predict_to(&mut self, t_s: f64) {
        if !t_s.is_finite() {
            return;
        }
        let max_step = self.config.max_predict_step_s.max(MIN_PREDICT_STEP_S);
        while self.t_s < t_s {
            let dt = (t_s - self.t_s).min(max_step);
            let gyro_fresh = self
                .last_imu_t_s
                .is_some_and(|t_imu| self.t_s - t_imu <= self.config.imu_timeout_s);
            let mut inputs = self.inputs;
            inputs.gyro_valid = gyro_fresh;
            let (x, f) = model::propagate(&self.x, &inputs, dt, self.config.gps_wander_time_s);
            self.x = x;
            self.p = f * self.p * f.transpose() + self.process_noise(dt, gyro_fresh, &inputs);
            self.p = 0.5 * (self.p + self.p.transpose());
            self.t_s += dt;
        }
    }

    /// Continuous white noise of the model integrated over `dt_s`.
    fn process_noise(&self, dt_s: f64, gyro_fresh: bool, inputs: &MotionInputs) -> StateMatrix {
        let c = &self.config;
        let mut q = StateMatrix::zeros();
        let pos = c.position_walk_density.powi(2) * dt_s;
        q[(N, N)] = pos;
        q[(E, E)] = pos;
        q[(D, D)] = pos;
        q[(PSI, PSI)] = if gyro_fresh {
            let ct = inputs.pitch_rad.cos().max(model::MIN_COS_PITCH);
            (c.gyro_noise_density / ct).powi(2) * dt_s
        } else {
            c.heading_walk_without_gyro_density.powi(2) * dt_s
        };
        // At the surface the velocity wanders with waves and drift, and GPS follows it. A
        // vehicle surfacing under way, awash with neither DVL nor GPS yet, keeps its velocity:
        // walking it would spend the first fix on a position that wandered off instead of on
        // what the dive says of the compass's bias.
        let gps_fresh = self
            .last_gps_t_s
            .is_some_and(|t| self.t_s - t <= GPS_FRESH_S);
        let hv_density = if self.x[D] < c.gps_max_depth_m && (gps_fresh || !self.propelled) {
            c.horizontal_velocity_walk_at_surface_density
        } else {
            c.horizontal_velocity_walk_density
        };
        let hv = hv_density.powi(2) * dt_s;
        q[(U, U)] = hv;
        q[(V, V)] = hv;
        q[(W, W)] = c.vertical_velocity_walk_density.powi(2) * dt_s;
        q[(BIAS_R, BIAS_R)] = c.gyro_bias_walk_density.powi(2) * dt_s;
        q[(BIAS_C, BIAS_C)] = c.compass_bias_walk_density.powi(2) * dt_s;
        q[(DVL_SCALE, DVL_SCALE)] = c.dvl_scale_walk_density.powi(2) * dt_s;
        // Gauss-Markov: variance tends to the wander's own, whatever the step.
        let decay = model::gps_wander_decay(dt_s, c.gps_wander_time_s);
        let wander = c.gps_wander_std_m.powi(2) * (1.0 - decay * decay);
        q[(GPS_N, GPS_N)] = wander;
        q[(GPS_E, GPS_E)] = wander;
        q
    }

    /// Say whether the propellers drive the vehicle: at the surface, before GPS is back, a
    /// driven vehicle keeps the velocity the DVL last gave, a stopped one drifts unknown.
    pub fn set_propelled(&mut self, propelled: bool) {
        self.propelled = propelled;
    }

    /// Take one reading: predict to its time, then fuse it (or say why not).
    pub fn handle(&mut self, stamped: &Stamped<SensorReading>) -> Result<Applied, NavError> {
        let sensor = stamped.reading.sensor();
        if !stamped.t_s.is_finite() {
            return Err(NavError::NonFinite {
                sensor,
                field: "time stamp",
            });
        }
        let lag_s = self.t_s - stamped.t_s;
        if lag_s > self.config.max_reading_lag_s {
            return Err(NavError::Stale {
                sensor,
                t_s: stamped.t_s,
                lag_s,
            });
        }
        let finite = |v: f64, field: &'static str| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(NavError::NonFinite { sensor, field })
            }
        };
        match &stamped.reading {
            SensorReading::Imu(imu) => {
                for (v, f) in imu.gyro_radps.iter().zip(["gyro p", "gyro q", "gyro r"]) {
                    finite(*v, f)?;
                }
                finite(imu.roll_rad, "roll")?;
                finite(imu.pitch_rad, "pitch")?;
                self.predict_to(stamped.t_s);
                self.inputs.q_radps = imu.gyro_radps[1];
                self.inputs.r_radps = imu.gyro_radps[2];
                self.inputs.roll_rad = imu.roll_rad;
                self.inputs.pitch_rad = imu.pitch_rad;
                self.last_imu_t_s = Some(stamped.t_s.max(self.t_s));
                Ok(Applied::Fused)
            }
            SensorReading::Compass(c) => {
                finite(c.heading_rad, "heading")?;
                self.predict_to(stamped.t_s);
                let mut h = SMatrix::<f64, 1, STATE_DIM>::zeros();
                h[(0, PSI)] = 1.0;
                h[(0, BIAS_C)] = 1.0;
                let innovation = SVector::<f64, 1>::new(wrap_angle(
                    c.heading_rad - self.x[PSI] - self.x[BIAS_C],
                ));
                let r = SMatrix::<f64, 1, 1>::new(self.config.compass_std_rad.powi(2));
                Ok(self.correct_gated(Corrected::Compass, innovation, h, r, &[PSI]))
            }
            SensorReading::Dvl(dvl) => {
                for (v, f) in dvl.velocity_mps.iter().zip(["u", "v", "w"]) {
                    finite(*v, f)?;
                }
                self.predict_to(stamped.t_s);
                if dvl.altitude_m.is_finite() && dvl.altitude_m >= 0.0 {
                    self.altitude_m = Some(dvl.altitude_m);
                }
                let mut h = SMatrix::<f64, 3, STATE_DIM>::zeros();
                h[(0, U)] = 1.0;
                h[(1, V)] = 1.0;
                h[(2, W)] = 1.0;
                let z = SVector::<f64, 3>::from(dvl.velocity_mps);
                let innovation = z - SVector::<f64, 3>::new(self.x[U], self.x[V], self.x[W]);
                let r = SMatrix::<f64, 3, 3>::identity() * self.config.dvl_std_mps.powi(2);
                Ok(self.correct_gated(Corrected::Dvl, innovation, h, r, &[U, V, W]))
            }
            SensorReading::Depth(d) => {
                finite(d.depth_m, "depth")?;
                self.predict_to(stamped.t_s);
                let mut h = SMatrix::<f64, 1, STATE_DIM>::zeros();
                h[(0, D)] = 1.0;
                let innovation = SVector::<f64, 1>::new(d.depth_m - self.x[D]);
                let r = SMatrix::<f64, 1, 1>::new(self.config.depth_std_m.powi(2));
                Ok(self.correct_gated(Corrected::Depth, innovation, h, r, &[D]))
            }
            SensorReading::Gps(fix) => {
                finite(fix.lat, "latitude")?;
                finite(fix.lon, "longitude")?;
                if fix.lat.abs() > 90.0 || fix.lon.abs() > 180.0 {
                    return Err(NavError::BadGpsPosition {
                        lat: fix.lat,
                        lon: fix.lon,
                    });
                }
                self.predict_to(stamped.t_s);
                if self.x[D] > self.config.gps_max_depth_m {
                    return Ok(Applied::Ignored);
                }
                self.last_gps_t_s = Some(stamped.t_s);
                let std_m = if fix.std_m.is_finite() {
                    fix.std_m
                } else {
                    GPS_UNKNOWN_STD_M
                };
                // The reported sigma covers wander and white noise; the wander is a state.
                let white_var = (std_m.powi(2) - self.config.gps_wander_std_m.powi(2))
                    .max(self.config.gps_min_std_m.powi(2));
                let (n, e) = self.origin.to_local(fix.lat, fix.lon);
                let mut h = SMatrix::<f64, 2, STATE_DIM>::zeros();
                h[(0, N)] = 1.0;
                h[(1, E)] = 1.0;
                h[(0, GPS_N)] = 1.0;
                h[(1, GPS_E)] = 1.0;
                let innovation = SVector::<f64, 2>::new(
                    n - self.x[N] - self.x[GPS_N],
                    e - self.x[E] - self.x[GPS_E],
                );
                let r = SMatrix::<f64, 2, 2>::identity() * white_var;
                Ok(self.correct_gated(Corrected::Gps, innovation, h, r, &[N, E]))
            }
            SensorReading::Altimeter(a) => {
                if a.altitude_m.is_finite() && a.altitude_m >= 0.0 {
                    self.altitude_m = Some(a.altitude_m);
                }
                Ok(Applied::Ignored)
            }
            SensorReading::Leak(_) | SensorReading::Battery(_) | SensorReading::Sonar(_) => {
                Ok(Applied::Ignored)
            }
        }
    }

    /// Gate and apply a correction, counting rejections; after too many in a row, inflate the
    /// measured states' variances by the innovation so the reading pulls the estimate back.
    fn correct_gated<const M: usize>(
        &mut self,
        which: Corrected,
        innovation: SVector<f64, M>,
        h: SMatrix<f64, M, STATE_DIM>,
        r: SMatrix<f64, M, M>,
        measured: &[usize; M],
    ) -> Applied {
        let (gate, limit) = match which {
            Corrected::Compass => (self.config.gate_compass, self.config.reanchor_after),
            Corrected::Dvl => (self.config.gate_dvl, self.config.reanchor_after),
            Corrected::Depth => (self.config.gate_depth, self.config.reanchor_after),
            Corrected::Gps => (self.config.gate_gps, self.config.gps_reanchor_after),
        };
        let slot = which as usize;
        if self.in_row[slot] >= limit {
            for (k, &i) in measured.iter().enumerate() {
                self.p[(i, i)] += innovation[k] * innovation[k];
            }
            self.in_row[slot] = 0;
            self.reanchors += 1;
            if self.correct(innovation, h, r, f64::INFINITY) {
                return Applied::Fused;
            }
        }
        if self.correct(innovation, h, r, gate) {
            self.in_row[slot] = 0;
            return Applied::Fused;
        }
        self.in_row[slot] += 1;
        let counter = match which {
            Corrected::Compass => &mut self.rejected.compass,
            Corrected::Dvl => &mut self.rejected.dvl,
            Corrected::Depth => &mut self.rejected.depth,
            Corrected::Gps => &mut self.rejected.gps,
        };
        *counter += 1;
        Applied::Gated
    }

    /// Kalman correction with a chi-square gate; Joseph form keeps `P` symmetric positive.
    /// Returns whether the measurement passed the gate (and was applied).
    fn correct<const M: usize>(
        &mut self,
        innovation: SVector<f64, M>,
        h: SMatrix<f64, M, STATE_DIM>,
        r: SMatrix<f64, M, M>,
        gate: f64,
    ) -> bool {
        let s = h * self.p * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else {
            return false;
        };
        let d2 = (innovation.transpose() * s_inv * innovation)[(0, 0)];
        if !d2.is_finite() || d2 > gate {
            return false;
        }
        let k = self.p * h.transpose() * s_inv;
        self.x += k * innovation;
        self.x[PSI] = wrap_angle(self.x[PSI]);
        let i_kh = StateMatrix::identity() - k * h;
        self.p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
        self.p = 0.5 * (self.p + self.p.transpose());
        true
    }

    /// The current estimate, with position and heading covariance filled in.
    pub fn estimate(&self) -> PoseEstimate {
        let yaw_rate = if self
            .last_imu_t_s
            .is_some_and(|t| self.t_s - t <= self.config.imu_timeout_s)
        {
            self.inputs.r_radps - self.x[BIAS_R]
        } else {
            0.0
        };
        PoseEstimate {
            t_s: self.t_s,
            north_m: self.x[N],
            east_m: self.x[E],
            depth_m: self.x[D],
            heading_rad: wrap_angle(self.x[PSI]),
            pitch_rad: self.inputs.pitch_rad,
            roll_rad: self.inputs.roll_rad,
            u_mps: self.x[U],
            v_mps: self.x[V],
            w_mps: self.x[W],
            yaw_rate_radps: yaw_rate,
            altitude_m: self.altitude_m,
            cov_ne_m2: [
                [self.p[(N, N)], self.p[(N, E)]],
                [self.p[(E, N)], self.p[(E, E)]],
            ],
            heading_var_rad2: self.p[(PSI, PSI)],
        }
    }
}
