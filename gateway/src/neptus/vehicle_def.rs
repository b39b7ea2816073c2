//! Neptus vehicle definitions for Kelpie's vehicles. Neptus plans for a system, offers its map
//! command menus and its payload settings only when it has a definition of it: an `.nvcl` file in
//! its `vehicles-defs/` (matched to the system by IMC address) and a parameters file in
//! `conf/params/` (the payloads its plan editor offers per maneuver). Kelpie's are SAM-class: a
//! 1.5 m by 0.16 m hull, the Goto, StationKeeping and FollowPath maneuvers the bridge flies, and
//! the sidescan and camera payloads that become a waypoint's `sensors`.
//!
//! The templates ship in `vehicle_defs/`; [`render`] fills in one vehicle (pure). The shell
//! writes them when the gateway runs with `--neptus-vehicle-defs DIR` (docs/neptus.md).

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use protocol::mission::VehicleLimits;

/// The vehicle definition template (placeholders `{{NAME}}`).
pub const NVCL_TEMPLATE: &str = include_str!("vehicle_defs/kelpie.nvcl");
/// The payload parameters template.
pub const PARAMS_TEMPLATE: &str = include_str!("vehicle_defs/kelpie.params.xml");
/// Every file the gateway writes carries this, so it overwrites its own files and no others.
pub const MARKER: &str = "Written by Kelpie's gateway";
/// Neptus reads parameters files of its language only; Kelpie writes the English one.
pub const PARAMS_LANGUAGE: &str = "en_US";

/// One vehicle's two files, as text.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleDef {
    /// `vehicles-defs/<id>.nvcl`.
    pub nvcl: String,
    /// `conf/params/<id>.en_US.xml`.
    pub params: String,
}

/// Why a definition cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DefError {
    #[error("vehicle id {0:?} cannot name a Neptus file (letters, digits, '-' and '_' only)")]
    BadId(String),
}

/// IMC address as Neptus writes it in a definition (`2C:5B`).
pub fn imc_id(address: u16) -> String {
    format!("{:02X}:{:02X}", address >> 8, address & 0xFF)
}

fn check_id(vehicle_id: &str) -> Result<(), DefError> {
    protocol::keys::validate_vehicle_id(vehicle_id)
        .map_err(|_| DefError::BadId(vehicle_id.to_string()))
}

/// The definition of vehicle `vehicle_id`, IMC system `address`, reachable at `service`.
pub fn render(vehicle_id: &str, address: u16, service: SocketAddr) -> Result<VehicleDef, DefError> {
    check_id(vehicle_id)?;
    let limits = VehicleLimits::sam();
    let fill = |template: &str| {
        template
            .replace("{{ID}}", vehicle_id)
            .replace("{{IMC_HEX}}", &format!("0x{address:04X}"))
            .replace("{{IMC_ID}}", &imc_id(address))
            .replace("{{HOST}}", &service.ip().to_string())
            .replace("{{PORT}}", &service.port().to_string())
            .replace("{{MIN_SPEED}}", &limits.min_speed_mps.to_string())
            .replace("{{MAX_SPEED}}", &limits.max_speed_mps.to_string())
            .replace("{{TOLERANCE}}", &limits.min_hold_radius_m.to_string())
    };
    Ok(VehicleDef {
        nvcl: fill(NVCL_TEMPLATE),
        params: fill(PARAMS_TEMPLATE),
    })
}

/// Where the two files of `vehicle_id` go in the Neptus directory `neptus_dir`.
pub fn paths(neptus_dir: &Path, vehicle_id: &str) -> Result<(PathBuf, PathBuf), DefError> {
    check_id(vehicle_id)?;
    Ok((
        neptus_dir
            .join("vehicles-defs")
            .join(format!("{vehicle_id}.nvcl")),
        neptus_dir
            .join("conf")
            .join("params")
            .join(format!("{vehicle_id}.{PARAMS_LANGUAGE}.xml")),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_definition_names_the_vehicle_its_address_socket_payloads_and_maneuvers() {
        let def = render("sim-1", 0x2C5B, "127.0.0.1:6002".parse().unwrap()).unwrap();
        assert!(!def.nvcl.contains("{{") && !def.params.contains("{{"));
        assert!(def.nvcl.contains("<id>sim-1</id>"));
        assert!(def.nvcl.contains("<imc-id>2C:5B</imc-id>"));
        assert!(def.nvcl.contains("<port>6002</port>"));
        assert!(def.nvcl.contains("<max-speed>2</max-speed>"));
        for maneuver in ["Goto", "StationKeeping", "FollowPath"] {
            assert!(
                def.nvcl
                    .contains(&format!("pt.lsts.neptus.mp.maneuvers.{maneuver}<")),
                "{maneuver}"
            );
        }
        assert!(!def.nvcl.contains("Loiter"), "only what the bridge flies");
        assert!(def.params.contains(r#"<section name="Sidescan""#));
        assert!(def.params.contains("<scope>maneuver</scope>"));
        assert!(def.nvcl.contains(MARKER) && def.params.contains(MARKER));
        assert_eq!(imc_id(0x0801), "08:01");
        let (nvcl, params) = paths(Path::new("/opt/neptus"), "sim-1").unwrap();
        assert_eq!(nvcl, Path::new("/opt/neptus/vehicles-defs/sim-1.nvcl"));
        assert_eq!(params, Path::new("/opt/neptus/conf/params/sim-1.en_US.xml"));
        assert!(render("../x", 1, "127.0.0.1:1".parse().unwrap()).is_err());
    }

    #[test]
    fn the_templates_are_well_formed_xml() {
        for text in [NVCL_TEMPLATE, PARAMS_TEMPLATE] {
            let mut depth = 0i32;
            let mut rest = text;
            while let Some(open) = rest.find('<') {
                let Some(close) = rest[open..].find('>') else {
                    panic!("unclosed tag")
                };
                let tag = &rest[open + 1..open + close];
                if let Some(comment) = tag.strip_prefix("!--") {
                    let end = rest[open..].find("-->").expect("comment closed");
                    let body = &rest[open + 4..open + end];
                    assert!(!body.contains("--"), "'--' inside a comment: {comment:?}");
                    rest = &rest[open + end + 3..];
                    continue;
                }
                if tag.starts_with('?') {
                } else if tag.starts_with('/') {
                    depth -= 1;
                } else if !tag.ends_with('/') {
                    depth += 1;
                }
                assert!(depth >= 0, "closing more than opened near {tag:?}");
                rest = &rest[open + close + 1..];
            }
            assert_eq!(depth, 0, "every element closed");
        }
    }
}
