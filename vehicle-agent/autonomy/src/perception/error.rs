//! The one error type of the perception module: every bad input is named, nothing panics.
//!
//! Must never carry IO errors: perception does no IO; the CLI wraps these in its own context.

/// What was wrong with the input to a perception function.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PerceptionError {
    /// A signal or ping had no samples.
    #[error("the signal is empty")]
    EmptySignal,
    /// A sample was NaN or infinite.
    #[error("sample {index} is not a finite number ({value})")]
    NonFiniteSample { index: usize, value: f64 },
    /// The change-point window is too small to split into two halves.
    #[error("window width {width} is too small: ruptures needs width >= 2 (half-window >= 1)")]
    WidthTooSmall { width: usize },
    /// A sub-sampling step of zero.
    #[error("jump must be at least 1")]
    ZeroJump,
    /// The signal is too short for the requested segmentation (ruptures' BadSegmentationParameters).
    #[error("signal of {len} samples is too short for {n_bkps} breakpoint(s) at jump {jump} (needs {needed})")]
    SignalTooShort {
        len: usize,
        n_bkps: usize,
        jump: usize,
        needed: usize,
    },
    /// A sonar ping with a non-positive or non-finite range.
    #[error("sonar range {range_m} m is not a positive finite number")]
    BadRange { range_m: f64 },
    /// A point with a non-finite coordinate.
    #[error("point {index} has a non-finite coordinate")]
    NonFinitePoint { index: usize },
    /// A mixture asked for no components.
    #[error("at least one mixture component is needed")]
    NoComponents,
    /// Fewer points than something needs.
    #[error("{what}: {got} points, at least {needed} needed")]
    TooFewPoints {
        what: &'static str,
        got: usize,
        needed: usize,
    },
    /// The buoys do not make the expected number of separate lines (some lines were not seen).
    #[error("fitted farm lines only {gap_m:.2} m apart (at least {needed_m} m expected): not enough lines seen")]
    LinesNotSeparated { gap_m: f64, needed_m: f64 },
    /// A configuration value out of its valid range.
    #[error("configuration {name} = {value} is invalid: {why}")]
    BadConfig {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
}

/// Check that every sample is finite; name the first one that is not.
pub(crate) fn check_finite(signal: &[f64]) -> Result<(), PerceptionError> {
    match signal.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(PerceptionError::NonFiniteSample {
            index,
            value: signal[index],
        }),
        None => Ok(()),
    }
}

/// Check that every 2-D point is finite.
pub(crate) fn check_points(points: &[[f64; 2]]) -> Result<(), PerceptionError> {
    match points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        Some(index) => Err(PerceptionError::NonFinitePoint { index }),
        None => Ok(()),
    }
}
