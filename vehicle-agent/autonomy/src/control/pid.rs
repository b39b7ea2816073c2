//! A PID controller with anti-windup, output saturation and an output rate limit.
//! Time is passed in; the controller never reads a clock and never returns a value outside
//! its limits, whatever the inputs.

use serde::{Deserialize, Serialize};

/// Proportional, integral and derivative gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

/// Output bounds and slew rate of a controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidLimits {
    /// Lowest and highest output.
    pub out_min: f64,
    pub out_max: f64,
    /// Fastest output change, units per second (`f64::INFINITY` for none).
    pub rate_per_s: f64,
}

impl PidLimits {
    /// Symmetric limits `+-max` with a slew rate.
    pub fn symmetric(max: f64, rate_per_s: f64) -> Self {
        Self {
            out_min: -max,
            out_max: max,
            rate_per_s,
        }
    }
}

/// A PID loop. The integral is frozen while the output is saturated in the direction the error
/// pushes (conditional integration), so it never winds up; the output is clamped and slewed.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    gains: PidGains,
    limits: PidLimits,
    /// Time integral of the error.
    integral: f64,
    last_t_s: Option<f64>,
    last_error: f64,
    last_output: f64,
}

/// Longest time step a single update integrates over, s: a long gap must not dump a
/// huge integral or derivative kick.
const MAX_DT_S: f64 = 0.5;

impl Pid {
    /// A controller at rest (zero integral, zero output).
    pub fn new(gains: PidGains, limits: PidLimits) -> Self {
        let (lo, hi) = ordered(limits.out_min, limits.out_max);
        Self {
            gains,
            limits: PidLimits {
                out_min: lo,
                out_max: hi,
                rate_per_s: limits.rate_per_s.abs(),
            },
            integral: 0.0,
            last_t_s: None,
            last_error: 0.0,
            last_output: 0.0_f64.clamp(lo, hi),
        }
    }

    /// Forget the integral and the derivative history; the output starts from `output`.
    pub fn reset(&mut self, output: f64) {
        self.integral = 0.0;
        self.last_t_s = None;
        self.last_error = 0.0;
        self.last_output = if output.is_finite() {
            output.clamp(self.limits.out_min, self.limits.out_max)
        } else {
            0.0
        };
    }

    /// The last output.
    pub fn output(&self) -> f64 {
        self.last_output
    }

    /// The integral term's current contribution to the output.
    pub fn integral_term(&self) -> f64 {
        self.gains.ki * self.integral
    }

    /// One update at time `t_s` on `error` (set-point minus measurement). `error_rate`, when
    /// known (e.g. a measured rate), replaces the finite-difference derivative. `feed_forward`
    /// is added before saturation. Non-finite inputs hold the last output.
    pub fn update(
        &mut self,
        t_s: f64,
        error: f64,
        error_rate: Option<f64>,
        feed_forward: f64,
    ) -> f64 {
        if !t_s.is_finite() || !error.is_finite() || !feed_forward.is_finite() {
            return self.last_output;
        }
        let dt = match self.last_t_s {
            Some(t0) if t_s > t0 => (t_s - t0).min(MAX_DT_S),
            Some(_) => 0.0,
            None => 0.0,
        };
        let derivative = match error_rate {
            Some(rate) if rate.is_finite() => rate,
            _ if dt > 0.0 => (error - self.last_error) / dt,
            _ => 0.0,
        };
        let unsat_without_i = self.gains.kp * error + self.gains.kd * derivative + feed_forward;
        // Conditional integration: integrate only if that does not push further into saturation.
        let candidate = self.integral + error * dt;
        let out_with_candidate = unsat_without_i + self.gains.ki * candidate;
        let pushes_high = out_with_candidate > self.limits.out_max && self.gains.ki * error > 0.0;
        let pushes_low = out_with_candidate < self.limits.out_min && self.gains.ki * error < 0.0;
        if !(pushes_high || pushes_low) {
            self.integral = candidate;
        }
        let raw = unsat_without_i + self.gains.ki * self.integral;
        let mut out = raw.clamp(self.limits.out_min, self.limits.out_max);
        if self.last_t_s.is_some() && self.limits.rate_per_s.is_finite() {
            let step = self.limits.rate_per_s * dt;
            out = out.clamp(self.last_output - step, self.last_output + step);
        }
        self.last_t_s = Some(t_s);
        self.last_error = error;
        self.last_output = out;
        out
    }
}

fn ordered(a: f64, b: f64) -> (f64, f64) {
    let a = if a.is_finite() { a } else { 0.0 };
    let b = if b.is_finite() { b } else { 0.0 };
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pi(limit: f64, rate: f64) -> Pid {
        Pid::new(
            PidGains {
                kp: 2.0,
                ki: 1.0,
                kd: 0.0,
            },
            PidLimits::symmetric(limit, rate),
        )
    }

    #[test]
    fn output_never_leaves_its_limits() {
        let mut pid = pi(1.0, f64::INFINITY);
        for k in 0..1000 {
            let out = pid.update(k as f64 * 0.01, 1e6 * ((k % 7) as f64 - 3.0), None, 0.0);
            assert!((-1.0..=1.0).contains(&out));
        }
    }

    #[test]
    fn integral_does_not_wind_up_while_saturated() {
        let mut pid = pi(1.0, f64::INFINITY);
        for k in 0..1000 {
            pid.update(k as f64 * 0.01, 10.0, None, 0.0);
        }
        // After 10 s saturated, the error reverses: the output must leave saturation at once.
        let out = pid.update(10.01, -0.6, None, 0.0);
        assert!(out < 0.0, "output {out} stayed wound up");
    }

    #[test]
    fn output_slews_no_faster_than_its_rate_limit() {
        let mut pid = pi(1.0, 0.5);
        let mut last = pid.update(0.0, 0.0, None, 0.0);
        for k in 1..300 {
            let out = pid.update(k as f64 * 0.01, 5.0, None, 0.0);
            assert!((out - last).abs() <= 0.5 * 0.01 + 1e-12);
            last = out;
        }
        assert!((last - 1.0).abs() < 1e-9);
    }

    #[test]
    fn integral_removes_a_constant_disturbance() {
        // Plant: x' = u - 0.3, PI drives x to 1.
        let mut pid = pi(5.0, f64::INFINITY);
        let mut x = 0.0;
        for k in 0..5000 {
            let u = pid.update(k as f64 * 0.01, 1.0 - x, None, 0.0);
            x += (u - 0.3) * 0.01;
        }
        assert!((x - 1.0).abs() < 1e-3, "{x}");
    }

    #[test]
    fn non_finite_input_holds_the_last_output() {
        let mut pid = pi(1.0, f64::INFINITY);
        let a = pid.update(0.0, 0.2, None, 0.0);
        assert_eq!(pid.update(0.1, f64::NAN, None, 0.0), a);
    }
}
