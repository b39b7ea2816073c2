//! Zenoh key expressions of the Kelpie key space (prefix `kelpie/`).
//!
//! Vehicle ids are checked before they are put in a key so that an id can never widen a key
//! expression (no `*`, `$`, `/` or `?`).

/// Key expression matching every vehicle's liveliness token.
pub const ALIVE_ALL: &str = "kelpie/v/*/alive";
/// Key expression matching every vehicle's telemetry.
pub const TELEMETRY_ALL: &str = "kelpie/v/*/telemetry";
/// Key expression matching everything every vehicle publishes.
pub const VEHICLE_ALL: &str = "kelpie/v/**";

/// Longest accepted vehicle id.
pub const MAX_VEHICLE_ID_LEN: usize = 64;

/// Why a vehicle id was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VehicleIdError {
    #[error("vehicle id is empty")]
    Empty,
    #[error("vehicle id is longer than {MAX_VEHICLE_ID_LEN} characters")]
    TooLong,
    #[error("vehicle id {0:?} may only contain letters, digits, '-' and '_'")]
    BadCharacter(String),
}

/// Check that `id` is a valid vehicle id: 1-64 of `[A-Za-z0-9_-]`.
pub fn validate_vehicle_id(id: &str) -> Result<(), VehicleIdError> {
    if id.is_empty() {
        return Err(VehicleIdError::Empty);
    }
    if id.len() > MAX_VEHICLE_ID_LEN {
        return Err(VehicleIdError::TooLong);
    }
    if !id
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(VehicleIdError::BadCharacter(id.to_string()));
    }
    Ok(())
}

/// The topics a vehicle publishes or serves, one per key of the design's key space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    Alive,
    Telemetry,
    MissionStatus,
    Bt,
    Map,
    Detections,
    Sonar,
    Events,
    Cmd,
    Mission,
    /// Queryable: the path a plan would be flown along ([`crate::PreviewRequest`]).
    Preview,
    /// What the vehicle is: its frame's origin, limits and energy figures.
    Profile,
}

impl Topic {
    /// The key suffix after `kelpie/v/{id}/`.
    pub fn suffix(self) -> &'static str {
        match self {
            Topic::Alive => "alive",
            Topic::Telemetry => "telemetry",
            Topic::MissionStatus => "mission/status",
            Topic::Bt => "bt",
            Topic::Map => "map",
            Topic::Detections => "detections",
            Topic::Sonar => "sonar",
            Topic::Events => "events",
            Topic::Cmd => "cmd",
            Topic::Mission => "mission",
            Topic::Preview => "mission/preview",
            Topic::Profile => "profile",
        }
    }

    const ALL: [Topic; 12] = [
        Topic::Alive,
        Topic::Telemetry,
        Topic::MissionStatus,
        Topic::Bt,
        Topic::Map,
        Topic::Detections,
        Topic::Sonar,
        Topic::Events,
        Topic::Cmd,
        Topic::Mission,
        Topic::Preview,
        Topic::Profile,
    ];
}

/// The key of `topic` for vehicle `id`; the id must be valid.
pub fn vehicle_key(id: &str, topic: Topic) -> Result<String, VehicleIdError> {
    validate_vehicle_id(id)?;
    Ok(format!("kelpie/v/{id}/{}", topic.suffix()))
}

/// Split a concrete key `kelpie/v/{id}/{suffix}` into the vehicle id and its topic.
pub fn parse_vehicle_key(key: &str) -> Option<(&str, Topic)> {
    let rest = key.strip_prefix("kelpie/v/")?;
    let (id, suffix) = rest.split_once('/')?;
    validate_vehicle_id(id).ok()?;
    let topic = Topic::ALL.into_iter().find(|t| t.suffix() == suffix)?;
    Some((id, topic))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_for_every_topic() {
        for topic in Topic::ALL {
            let key = vehicle_key("sam-1", topic).expect("valid id");
            assert_eq!(parse_vehicle_key(&key), Some(("sam-1", topic)));
        }
    }

    #[test]
    fn ids_that_would_widen_a_key_are_refused() {
        for bad in ["", "a/b", "*", "a**", "x$", "a b"] {
            assert!(vehicle_key(bad, Topic::Cmd).is_err(), "{bad:?} accepted");
        }
        assert_eq!(
            vehicle_key(&"a".repeat(65), Topic::Cmd),
            Err(VehicleIdError::TooLong)
        );
    }

    #[test]
    fn foreign_keys_are_not_parsed() {
        assert_eq!(parse_vehicle_key("other/v/a/telemetry"), None);
        assert_eq!(parse_vehicle_key("kelpie/v/a/unknown"), None);
        assert_eq!(parse_vehicle_key("kelpie/v/a"), None);
    }
}
