//! The filter's state vector and its motion model (kinematics driven by gyro rates and attitude).
//! Pure functions of state, inputs and a time step; no measurement handling lives here.

use nalgebra::{SMatrix, SVector};

use hardware::pose::wrap_angle;

/// Number of states: north, east, depth, heading, u, v, w, yaw-gyro bias, compass bias, GPS
/// error north and east, DVL scale error.
pub const STATE_DIM: usize = 12;
/// Index of north position, m.
pub const N: usize = 0;
/// Index of east position, m.
pub const E: usize = 1;
/// Index of depth, m (down positive).
pub const D: usize = 2;
/// Index of heading, rad.
pub const PSI: usize = 3;
/// Index of body forward velocity over ground as the DVL measures it, m/s.
pub const U: usize = 4;
/// Index of body starboard velocity over ground, m/s.
pub const V: usize = 5;
/// Index of body downward velocity over ground, m/s.
pub const W: usize = 6;
/// Index of the yaw-gyro bias, rad/s.
pub const BIAS_R: usize = 7;
/// Index of the compass bias (its residual deviation: compass reading minus true heading), rad.
pub const BIAS_C: usize = 8;
/// Index of the GPS receiver's slowly wandering error, north, m (fix minus true position).
pub const GPS_N: usize = 9;
/// Index of the GPS receiver's slowly wandering error, east, m.
pub const GPS_E: usize = 10;
/// Index of the DVL's scale error k: it reads (1 + k) times the velocity over ground, m/m.
pub const DVL_SCALE: usize = 11;

/// The state vector `[n, e, d, psi, u, v, w, b_r, b_c, g_n, g_e, k]`. The velocities are what
/// the DVL measures; the position moves by them divided by (1 + k). (Putting k in the DVL's
/// measurement instead makes it look observable from the DVL alone, which it is not: only
/// position fixes around a leg show it, as along-track drift.)
pub type StateVector = SVector<f64, STATE_DIM>;
/// A state covariance or Jacobian.
pub type StateMatrix = SMatrix<f64, STATE_DIM, STATE_DIM>;

/// Smallest 1 + k the motion model divides by (keeps a wild scale estimate finite).
const MIN_DVL_GAIN: f64 = 0.5;
/// Smallest |cos(pitch)| used in the Euler-rate equation (keeps it finite near +-90 deg pitch).
pub(crate) const MIN_COS_PITCH: f64 = 0.1;

/// The inputs that drive a prediction: body rates and attitude from the IMU/AHRS.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionInputs {
    /// Body pitch rate q and yaw rate r as measured (yaw bias included), rad/s.
    pub q_radps: f64,
    pub r_radps: f64,
    pub roll_rad: f64,
    pub pitch_rad: f64,
    /// Whether the gyro is fresh; without it heading is held and its uncertainty grows faster.
    pub gyro_valid: bool,
}

/// Body-to-NED rotation of roll and pitch only (heading applied separately), row major.
fn level_rotation(roll_rad: f64, pitch_rad: f64) -> [[f64; 3]; 3] {
    let (sp, cp) = roll_rad.sin_cos();
    let (st, ct) = pitch_rad.sin_cos();
    // R = Ry(theta) * Rx(phi)
    [
        [ct, st * sp, st * cp],
        [0.0, cp, -sp],
        [-st, ct * sp, ct * cp],
    ]
}

/// Heading rate from body rates (ZYX Euler kinematics), with the yaw bias removed.
pub fn heading_rate_radps(inputs: &MotionInputs, bias_r_radps: f64) -> f64 {
    if !inputs.gyro_valid {
        return 0.0;
    }
    let (sp, cp) = inputs.roll_rad.sin_cos();
    let ct = inputs.pitch_rad.cos().max(MIN_COS_PITCH);
    (inputs.q_radps * sp + (inputs.r_radps - bias_r_radps) * cp) / ct
}

/// Propagate the state by `dt_s` (Euler step) and return the new state with the Jacobian
/// `F = d f / d x` of the step. The compass bias is constant; the GPS error decays towards zero
/// as a first-order Gauss-Markov process with time constant `gps_wander_time_s`.
pub fn propagate(
    x: &StateVector,
    inputs: &MotionInputs,
    dt_s: f64,
    gps_wander_time_s: f64,
) -> (StateVector, StateMatrix) {
    let r = level_rotation(inputs.roll_rad, inputs.pitch_rad);
    let body = [x[U], x[V], x[W]];
    let lvl = |row: usize| r[row][0] * body[0] + r[row][1] * body[1] + r[row][2] * body[2];
    let (b1, b2, b3) = (lvl(0), lvl(1), lvl(2));
    let (s, c) = x[PSI].sin_cos();
    // The DVL's velocities turned into velocity over ground.
    let g = 1.0 / (1.0 + x[DVL_SCALE]).max(MIN_DVL_GAIN);
    let n_dot = g * (c * b1 - s * b2);
    let e_dot = g * (s * b1 + c * b2);
    let d_dot = g * b3;
    let psi_dot = heading_rate_radps(inputs, x[BIAS_R]);

    let mut next = *x;
    next[N] += n_dot * dt_s;
    next[E] += e_dot * dt_s;
    next[D] += d_dot * dt_s;
    next[PSI] = wrap_angle(x[PSI] + psi_dot * dt_s);
    let decay = gps_wander_decay(dt_s, gps_wander_time_s);
    next[GPS_N] = x[GPS_N] * decay;
    next[GPS_E] = x[GPS_E] * decay;

    let mut f = StateMatrix::identity();
    f[(GPS_N, GPS_N)] = decay;
    f[(GPS_E, GPS_E)] = decay;
    f[(N, PSI)] = -e_dot * dt_s;
    f[(E, PSI)] = n_dot * dt_s;
    for (k, idx) in [U, V, W].into_iter().enumerate() {
        // d(level velocity)/d(body velocity) is the level rotation; then rotate by heading.
        f[(N, idx)] = g * (c * r[0][k] - s * r[1][k]) * dt_s;
        f[(E, idx)] = g * (s * r[0][k] + c * r[1][k]) * dt_s;
        f[(D, idx)] = g * r[2][k] * dt_s;
    }
    // d(g v)/dk = -g^2 v = -g (g v).
    f[(N, DVL_SCALE)] = -g * n_dot * dt_s;
    f[(E, DVL_SCALE)] = -g * e_dot * dt_s;
    f[(D, DVL_SCALE)] = -g * d_dot * dt_s;
    if inputs.gyro_valid {
        let cp = inputs.roll_rad.cos();
        let ct = inputs.pitch_rad.cos().max(MIN_COS_PITCH);
        f[(PSI, BIAS_R)] = -cp / ct * dt_s;
    }
    (next, f)
}

/// Factor by which a Gauss-Markov error with time constant `time_s` decays over `dt_s`
/// (1 for a non-positive or non-finite time constant: a constant error).
pub fn gps_wander_decay(dt_s: f64, time_s: f64) -> f64 {
    if time_s.is_finite() && time_s > 0.0 {
        (-dt_s / time_s).exp()
    } else {
        1.0
    }
}
