//! Shared test support: where the Python peers (ruptures, scikit-learn, imcpy) live.
//!
//! Used by the cross-check tests through `mod support;`. A missing interpreter fails the test with
//! the README's command; it never lets a cross-check pass silently.

use std::path::{Path, PathBuf};

/// The Python interpreter holding the peers: `$KELPIE_PYTHON`, else `<workspace>/.venv/bin/python3`.
/// Panics (failing the test) with how to get them when neither exists.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("KELPIE_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python3");
    assert!(
        venv.exists(),
        "the Python peers are missing: set KELPIE_PYTHON or create {} with ruptures, scikit-learn, \
         numpy and imcpy (run the tests as the README says, e.g. \
         KELPIE_PYTHON=/work/venv/bin/python cargo test -p vehicle-agent)",
        venv.display()
    );
    venv
}
