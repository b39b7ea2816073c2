//! The vehicle clock of the real-time shell: wall seconds since start, scaled by `--time-scale`,
//! and the Unix stamps put on what the vehicle publishes. Pure arithmetic on values passed in;
//! it must never read a clock itself.

use thiserror::Error;

/// Slowest time scale accepted (ten wall seconds per vehicle second: watching a manoeuvre).
pub const MIN_TIME_SCALE: f64 = 0.1;
/// Fastest time scale accepted: a 12-minute inspection in about 7 s of wall time, still within
/// what one core steps (the full stack runs about 1000x real time in the dev profile).
pub const MAX_TIME_SCALE: f64 = 100.0;

/// Why a time scale is refused; `flag` names the command-line flag it came from.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TimeScaleError {
    #[error("{flag}: {value:?} is not a number")]
    NotANumber { flag: &'static str, value: String },
    #[error("{flag}: {value} must be finite and within [{MIN_TIME_SCALE}, {MAX_TIME_SCALE}]")]
    OutOfRange { flag: &'static str, value: f64 },
}

/// How many vehicle-clock seconds pass per wall-clock second (1 is real time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeScale(f64);

impl TimeScale {
    /// Real time.
    pub const REAL_TIME: TimeScale = TimeScale(1.0);

    /// A scale within [`MIN_TIME_SCALE`, `MAX_TIME_SCALE`], refused otherwise naming `flag`.
    pub fn new(factor: f64, flag: &'static str) -> Result<Self, TimeScaleError> {
        if factor.is_finite() && (MIN_TIME_SCALE..=MAX_TIME_SCALE).contains(&factor) {
            Ok(Self(factor))
        } else {
            Err(TimeScaleError::OutOfRange {
                flag,
                value: factor,
            })
        }
    }

    /// Parse a flag's text, e.g. `"20"`.
    pub fn parse(text: &str, flag: &'static str) -> Result<Self, TimeScaleError> {
        let factor: f64 = text
            .trim()
            .parse()
            .map_err(|_| TimeScaleError::NotANumber {
                flag,
                value: text.to_string(),
            })?;
        Self::new(factor, flag)
    }

    /// The factor.
    pub fn factor(self) -> f64 {
        self.0
    }
}

impl Default for TimeScale {
    fn default() -> Self {
        Self::REAL_TIME
    }
}

/// clap value parser for `vehicle-agent run --time-scale`.
pub fn parse_run_time_scale(text: &str) -> Result<TimeScale, TimeScaleError> {
    TimeScale::parse(text, "--time-scale")
}

/// The vehicle clock of one run: where the wall clock stood at the start and how fast the vehicle
/// clock goes.
///
/// Stamps (`time_unix_s` of telemetry, status, map and events) are wall-clock Unix times: the
/// moment the vehicle clock showed `t_s`, i.e. `unix_at_start + t_s / scale`. At scale 1 that is
/// the vehicle clock itself; under a time scale the stamps stay real times (tracks, the audit
/// trail and Neptus stay on the shore's clock and never run into the future) while the vehicle's
/// own seconds pass X times faster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleClock {
    unix_at_start_s: f64,
    scale: TimeScale,
}

impl VehicleClock {
    /// A clock started at Unix time `unix_at_start_s`.
    pub fn new(unix_at_start_s: f64, scale: TimeScale) -> Self {
        Self {
            unix_at_start_s,
            scale,
        }
    }

    /// Vehicle-clock seconds after `wall_elapsed_s` wall seconds since the start.
    pub fn vehicle_t_s(&self, wall_elapsed_s: f64) -> f64 {
        wall_elapsed_s * self.scale.factor()
    }

    /// The wall-clock Unix time at which the vehicle clock showed `vehicle_t_s`.
    pub fn unix_s(&self, vehicle_t_s: f64) -> f64 {
        self.unix_at_start_s + vehicle_t_s / self.scale.factor()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_scale_accepts_its_whole_range_including_the_ends() {
        for factor in [0.1, 1.0, 20.0, 100.0] {
            assert_eq!(
                TimeScale::new(factor, "--time-scale").map(TimeScale::factor),
                Ok(factor)
            );
        }
        assert_eq!(
            parse_run_time_scale(" 20 ").map(TimeScale::factor),
            Ok(20.0)
        );
    }

    #[test]
    fn time_scale_refuses_out_of_range_and_non_finite_values_naming_the_flag() {
        for text in ["0", "0.09", "100.5", "-1", "NaN", "inf", "-inf", "1e9"] {
            let err = parse_run_time_scale(text).expect_err(text);
            assert!(
                matches!(
                    err,
                    TimeScaleError::OutOfRange {
                        flag: "--time-scale",
                        ..
                    }
                ),
                "{text}: {err:?}"
            );
            assert!(err.to_string().starts_with("--time-scale: "), "{err}");
        }
    }

    #[test]
    fn time_scale_refuses_text_that_is_not_a_number_naming_the_flag() {
        let err = TimeScale::parse("fast", "--sim-time-scale").expect_err("not a number");
        assert_eq!(
            err,
            TimeScaleError::NotANumber {
                flag: "--sim-time-scale",
                value: "fast".into()
            }
        );
        assert!(err.to_string().contains("--sim-time-scale"), "{err}");
    }

    #[test]
    fn vehicle_clock_runs_scale_times_faster_and_stamps_stay_on_the_wall_clock() {
        let clock = VehicleClock::new(1_000.0, TimeScale::new(20.0, "t").unwrap());
        assert_eq!(clock.vehicle_t_s(3.0), 60.0);
        // What the vehicle did at its 60 s happened 3 wall seconds after the start.
        assert_eq!(clock.unix_s(60.0), 1_003.0);
        assert_eq!(clock.unix_s(clock.vehicle_t_s(7.5)), 1_007.5);
    }

    #[test]
    fn vehicle_clock_at_real_time_is_the_wall_clock() {
        let clock = VehicleClock::new(50.0, TimeScale::REAL_TIME);
        assert_eq!(clock.vehicle_t_s(2.5), 2.5);
        assert_eq!(clock.unix_s(2.5), 52.5);
    }
}
