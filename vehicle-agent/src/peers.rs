//! Where the Python peers live (ruptures, scikit-learn, imcpy: the independent implementations
//! Kelpie is cross-checked and benchmarked against): `$KELPIE_PYTHON`, else the `.venv` the
//! README's test command creates at the workspace root. Used by `sss bench` and the cross-checks.

use std::path::{Path, PathBuf};

use anyhow::bail;

/// The Python interpreter holding the peers, or an error saying how to get them.
pub fn python() -> anyhow::Result<PathBuf> {
    if let Some(p) = std::env::var_os("KELPIE_PYTHON") {
        let p = PathBuf::from(p);
        if !p.exists() {
            bail!(
                "KELPIE_PYTHON={} does not exist: the Python peers are missing (run the README's \
                 test command)",
                p.display()
            );
        }
        return Ok(p);
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python3");
    if !venv.exists() {
        bail!(
            "the Python peers are missing: set KELPIE_PYTHON to a Python with ruptures, \
             scikit-learn, numpy and imcpy, or run the README's test command (it creates {})",
            venv.display()
        );
    }
    Ok(venv)
}
