//! Shared test support: where the Python peers (ruptures, scikit-learn, imcpy) live.
//!
//! Used by the cross-check tests through `mod support;`. A missing interpreter fails the test with
//! the README's command; it never lets a cross-check pass silently.

use std::path::PathBuf;

/// The Python interpreter holding the peers ([`vehicle_agent::peers::python`]); panics (failing
/// the test) with how to get them when there is none.
pub fn python() -> PathBuf {
    vehicle_agent::peers::python().unwrap_or_else(|e| panic!("{e:#}"))
}
