//! A pose in the local NED frame: the navigation filter's belief that guidance, control and
//! perception use, and the shape in which the simulator reports its truth for scoring.

/// Estimated pose and velocity in the local NED frame (metres from the farm origin).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseEstimate {
    /// Vehicle-clock time of the estimate, s.
    pub t_s: f64,
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
    /// Heading clockwise from north, rad, in [-pi, pi).
    pub heading_rad: f64,
    pub pitch_rad: f64,
    pub roll_rad: f64,
    /// Body-frame velocity: forward, starboard, down, m/s.
    pub u_mps: f64,
    pub v_mps: f64,
    pub w_mps: f64,
    /// Yaw rate, rad/s, gyro bias removed.
    pub yaw_rate_radps: f64,
    /// Altitude above the seabed when known.
    pub altitude_m: Option<f64>,
    /// Covariance of (north, east), m^2.
    pub cov_ne_m2: [[f64; 2]; 2],
    /// Variance of the heading, rad^2.
    pub heading_var_rad2: f64,
}

impl PoseEstimate {
    /// Speed over the ground in the horizontal plane, m/s.
    pub fn speed_mps(&self) -> f64 {
        self.u_mps.hypot(self.v_mps)
    }

    /// One-sigma horizontal position uncertainty (square root of the mean of the two variances).
    pub fn position_std_m(&self) -> f64 {
        (0.5 * (self.cov_ne_m2[0][0] + self.cov_ne_m2[1][1]))
            .max(0.0)
            .sqrt()
    }
}

/// Wrap an angle to [-pi, pi) (defined once, in the shared contract).
pub use protocol::geo::wrap_angle;
