//! Writing Neptus vehicle definitions (`--neptus-vehicle-defs`) into a Neptus directory: each
//! bridged vehicle's pair of files, replacing only files Kelpie wrote.

use std::path::{Path, PathBuf};

use super::super::core::BridgeConfig;
use super::super::vehicle_def::{self, MARKER};

/// Write the vehicle's Neptus definition into `neptus_dir`; files of those names that Kelpie did
/// not write are left alone (and nothing is written). Returns the paths written.
pub(crate) fn write_vehicle_def(
    neptus_dir: &Path,
    config: &BridgeConfig,
) -> Result<Vec<PathBuf>, String> {
    let id = &config.vehicle_id;
    let def = vehicle_def::render(id, config.address, config.service).map_err(|e| e.to_string())?;
    let (nvcl, params) = vehicle_def::paths(neptus_dir, id).map_err(|e| e.to_string())?;
    let files = [(nvcl, def.nvcl), (params, def.params)];
    for (path, _) in &files {
        if let Ok(existing) = std::fs::read_to_string(path) {
            if !existing.contains(MARKER) {
                return Err(format!(
                    "{} exists and is not Kelpie's; left as it is",
                    path.display()
                ));
            }
        }
    }
    let mut written = Vec::new();
    for (path, text) in files {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definitions_are_written_and_rewritten_but_foreign_files_are_left_alone() {
        let dir = std::env::temp_dir().join(format!("kelpie-neptus-defs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let config = BridgeConfig {
            vehicle_id: "sim-1".into(),
            address: 0x2C5B,
            service: "127.0.0.1:6002".parse().unwrap(),
            announce_to: vec![],
            allow: Default::default(),
        };
        let written = write_vehicle_def(&dir, &config).expect("written");
        assert_eq!(written.len(), 2);
        let nvcl = std::fs::read_to_string(&written[0]).unwrap();
        assert!(nvcl.contains("<imc-id>2C:5B</imc-id>"));
        assert!(
            write_vehicle_def(&dir, &config).is_ok(),
            "its own files are replaced"
        );
        std::fs::write(&written[1], "<config/>").unwrap();
        let err = write_vehicle_def(&dir, &config).unwrap_err();
        assert!(err.contains("is not Kelpie's"), "{err}");
        assert_eq!(std::fs::read_to_string(&written[1]).unwrap(), "<config/>");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
