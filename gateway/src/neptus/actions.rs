//! What a Neptus plan's start and end actions ask of a Kelpie vehicle. Neptus puts a
//! SetEntityParameters per payload into every maneuver's start actions (`Sidescan`: `Active`,
//! `Range`, `Frequency`; `Camera`: `Active`; ...). The actions are followed in the order the plan
//! runs them, entity parameters kept from one maneuver to the next as a vehicle keeps them
//! (Push/PopEntityParameters included), and each maneuver's active Kelpie payloads become its
//! waypoints' `sensors`. What does not apply to a Kelpie vehicle is accepted and noted; only an
//! action the vehicle would not carry out although the plan's safety depends on it is refused,
//! named by where it is. Pure; it never stores or sends anything.

use std::collections::BTreeMap;
use std::fmt;

use imc::{Message, SetEntityParameters};

/// Neptus payload entities that are Kelpie sensors: (entity name, Kelpie sensor name).
pub const PAYLOADS: [(&str, &str); 2] = [("Sidescan", "sidescan"), ("Camera", "camera")];
/// The entity parameter that switches a payload on or off.
pub const ACTIVE: &str = "Active";
/// Entities whose parameters steer the vehicle (DUNE's path controller): a setting that turns
/// one of their features on is a plan a Kelpie vehicle would fly differently.
const STEERING_ENTITIES: [&str; 2] = ["Path Control", "Remote Control"];

/// Where an action sits in a plan.
#[derive(Debug, Clone, PartialEq)]
pub enum Place {
    PlanStart(usize),
    PlanEnd(usize),
    ManeuverStart {
        maneuver: String,
        index: usize,
    },
    ManeuverEnd {
        maneuver: String,
        index: usize,
    },
    Transition {
        from: String,
        to: String,
        index: usize,
    },
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::PlanStart(i) => write!(f, "plan start action {i}"),
            Place::PlanEnd(i) => write!(f, "plan end action {i}"),
            Place::ManeuverStart { maneuver, index } => {
                write!(f, "maneuver {maneuver:?} start action {index}")
            }
            Place::ManeuverEnd { maneuver, index } => {
                write!(f, "maneuver {maneuver:?} end action {index}")
            }
            Place::Transition { from, to, index } => {
                write!(f, "transition {from:?} -> {to:?} action {index}")
            }
        }
    }
}

/// An action that makes the plan unsafe for a Kelpie vehicle, or that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{place} ({message}): {why}")]
pub struct ActionError {
    pub place: Place,
    /// The action's IMC name, with the entity for entity parameters.
    pub message: String,
    pub why: String,
}

/// Entity parameters as a vehicle holds them while a plan runs.
#[derive(Debug, Clone, Default)]
pub struct Payloads {
    params: BTreeMap<String, BTreeMap<String, String>>,
    pushed: BTreeMap<String, Vec<BTreeMap<String, String>>>,
    notes: Vec<String>,
}

fn truthy(value: &str) -> Option<bool> {
    match value.trim().to_ascii_lowercase().as_str() {
        "true" | "1" | "yes" | "on" => Some(true),
        "false" | "0" | "no" | "off" => Some(false),
        _ => None,
    }
}

/// Whether a parameter value turns its feature on: a true boolean or a non-zero number.
fn enables(value: &str) -> bool {
    truthy(value).unwrap_or_else(|| value.trim().parse::<f64>().is_ok_and(|v| v != 0.0))
}

impl Payloads {
    /// No parameter set yet: every payload off.
    pub fn new() -> Self {
        Self::default()
    }

    /// The Kelpie sensors on now, in [`PAYLOADS`] order.
    pub fn sensors(&self) -> Vec<String> {
        PAYLOADS
            .iter()
            .filter(|(entity, _)| {
                self.params
                    .get(*entity)
                    .and_then(|p| p.get(ACTIVE))
                    .and_then(|v| truthy(v))
                    .unwrap_or(false)
            })
            .map(|(_, sensor)| sensor.to_string())
            .collect()
    }

    /// What was accepted but not applied, once each, in the order met.
    pub fn into_notes(self) -> Vec<String> {
        self.notes
    }

    fn note(&mut self, text: String) {
        if !self.notes.contains(&text) {
            self.notes.push(text);
        }
    }

    /// Carry out `actions` found at `place(i)`.
    pub fn apply(
        &mut self,
        actions: &[Message],
        place: impl Fn(usize) -> Place,
    ) -> Result<(), ActionError> {
        for (i, action) in actions.iter().enumerate() {
            self.apply_one(action, || place(i))?;
        }
        Ok(())
    }

    fn apply_one(
        &mut self,
        action: &Message,
        place: impl Fn() -> Place,
    ) -> Result<(), ActionError> {
        let refuse = |message: String, why: &str| ActionError {
            place: place(),
            message,
            why: why.to_string(),
        };
        match action {
            Message::SetEntityParameters(set) => self.set(set, &place),
            Message::PushEntityParameters(p) => {
                let saved = self.params.get(&p.name).cloned().unwrap_or_default();
                self.pushed.entry(p.name.clone()).or_default().push(saved);
                Ok(())
            }
            Message::PopEntityParameters(p) => {
                match self.pushed.get_mut(&p.name).and_then(Vec::pop) {
                    Some(saved) => {
                        self.params.insert(p.name.clone(), saved);
                    }
                    None => self.note(format!(
                        "PopEntityParameters {:?} without a push: nothing restored",
                        p.name
                    )),
                }
                Ok(())
            }
            Message::Abort(_) => Err(refuse(
                "Abort".into(),
                "the plan counts on an Abort there, which the bridge does not carry out as a plan \
                 action; end the plan instead (a Kelpie vehicle surfaces when its plan ends)",
            )),
            Message::Goto(_)
            | Message::FollowPath(_)
            | Message::StationKeeping(_)
            | Message::PlanControl(_)
            | Message::PlanSpecification(_)
            | Message::PlanDB(_) => Err(refuse(
                action.name().into(),
                "a plan action that moves the vehicle or starts another plan is not carried out \
                 by a Kelpie vehicle; make it a maneuver of this plan",
            )),
            Message::LblConfig(_) => {
                self.note("LblConfig: Kelpie vehicles navigate without LBL beacons".into());
                Ok(())
            }
            Message::LoggingControl(_) => {
                self.note("LoggingControl: a Kelpie vehicle always logs".into());
                Ok(())
            }
            other => {
                self.note(format!(
                    "{}: does nothing as a plan action on a Kelpie vehicle",
                    other.name()
                ));
                Ok(())
            }
        }
    }

    fn set(
        &mut self,
        set: &SetEntityParameters,
        place: &impl Fn() -> Place,
    ) -> Result<(), ActionError> {
        let entity = set.name.as_str();
        let refuse = |why: String| ActionError {
            place: place(),
            message: format!("SetEntityParameters {entity:?}"),
            why,
        };
        let payload = PAYLOADS.iter().find(|(e, _)| *e == entity);
        let steering = STEERING_ENTITIES.contains(&entity);
        for p in &set.params {
            if payload.is_some() && p.name == ACTIVE && truthy(&p.value).is_none() {
                return Err(refuse(format!(
                    "{ACTIVE} = {:?} is neither true nor false",
                    p.value
                )));
            }
            if steering && enables(&p.value) {
                return Err(refuse(format!(
                    "{:?} = {:?} asks for a controller feature a Kelpie vehicle does not have, \
                     so it would not fly the plan as made; set it to {} or remove it",
                    p.name,
                    p.value,
                    if truthy(&p.value).is_some() {
                        "false"
                    } else {
                        "0"
                    }
                )));
            }
            match payload {
                Some(_) if p.name == ACTIVE => {}
                Some(_) => self.note(format!(
                    "{entity} {}: not applied (the vehicle keeps its own setting)",
                    p.name
                )),
                None if steering => {}
                None => self.note(format!("{entity}: not a payload of a Kelpie vehicle")),
            }
            self.params
                .entry(entity.to_string())
                .or_default()
                .insert(p.name.clone(), p.value.clone());
        }
        Ok(())
    }
}

/// A SetEntityParameters that switches Kelpie payload `entity` on or off.
pub fn set_active(entity: &str, on: bool) -> Message {
    Message::SetEntityParameters(SetEntityParameters {
        name: entity.to_string(),
        params: vec![imc::EntityParameter {
            name: ACTIVE.to_string(),
            value: if on { "true" } else { "false" }.to_string(),
        }],
    })
}

/// The start actions of a maneuver whose legs run `sensors`: every Kelpie payload set on or off.
pub fn start_actions(sensors: &[String]) -> Vec<Message> {
    PAYLOADS
        .iter()
        .map(|(entity, sensor)| set_active(entity, sensors.iter().any(|s| s == sensor)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use imc::{EntityParameter, PopEntityParameters, PushEntityParameters};

    pub(crate) fn set(entity: &str, params: &[(&str, &str)]) -> Message {
        Message::SetEntityParameters(SetEntityParameters {
            name: entity.into(),
            params: params
                .iter()
                .map(|(n, v)| EntityParameter {
                    name: (*n).into(),
                    value: (*v).into(),
                })
                .collect(),
        })
    }

    fn at(i: usize) -> Place {
        Place::ManeuverStart {
            maneuver: "1".into(),
            index: i,
        }
    }

    #[test]
    fn the_lauv_payload_block_turns_the_sidescan_on_and_notes_the_rest() {
        let mut p = Payloads::new();
        let actions = vec![
            set(
                "Sidescan",
                &[("Active", "true"), ("Frequency", "770"), ("Range", "30")],
            ),
            set("Camera", &[("Active", "false")]),
            set("LBL", &[("Active", "false")]),
            set("Multibeam", &[("Active", "true"), ("Range", "20")]),
            set("Path Control", &[("Bottom Track -- Minimum Depth", "0.0")]),
        ];
        p.apply(&actions, at).expect("accepted");
        assert_eq!(p.sensors(), vec!["sidescan".to_string()]);
        p.apply(&[set("Camera", &[("Active", "true")])], at)
            .expect("accepted");
        assert_eq!(
            p.sensors(),
            vec!["sidescan", "camera"],
            "kept between maneuvers"
        );
        let notes = p.into_notes();
        assert!(
            notes.iter().any(|n| n.contains("Sidescan Range")),
            "{notes:?}"
        );
        assert!(
            notes.iter().any(|n| n.starts_with("Multibeam")),
            "{notes:?}"
        );
        assert_eq!(
            notes.iter().filter(|n| n.starts_with("Multibeam")).count(),
            1,
            "each note once: {notes:?}"
        );
    }

    #[test]
    fn push_and_pop_restore_a_payload_and_a_bad_value_is_refused_by_place() {
        let mut p = Payloads::new();
        p.apply(&[set("Sidescan", &[("Active", "true")])], at)
            .unwrap();
        p.apply(
            &[
                Message::PushEntityParameters(PushEntityParameters {
                    name: "Sidescan".into(),
                }),
                set("Sidescan", &[("Active", "false")]),
            ],
            at,
        )
        .unwrap();
        assert!(p.sensors().is_empty());
        p.apply(
            &[Message::PopEntityParameters(PopEntityParameters {
                name: "Sidescan".into(),
            })],
            at,
        )
        .unwrap();
        assert_eq!(p.sensors(), vec!["sidescan"]);
        let err = p
            .apply(&[set("Sidescan", &[("Active", "maybe")])], at)
            .unwrap_err();
        assert!(
            err.to_string()
                .starts_with("maneuver \"1\" start action 0 (SetEntityParameters \"Sidescan\")"),
            "{err}"
        );
    }

    #[test]
    fn bottom_tracking_remote_control_and_abort_actions_are_refused() {
        for action in [
            set("Path Control", &[("Bottom Track -- Minimum Depth", "3.0")]),
            set("Remote Control", &[("Active", "true")]),
            Message::Abort(imc::Abort {}),
        ] {
            let err = Payloads::new().apply(&[action], at).unwrap_err();
            assert_eq!(err.place, at(0), "{err}");
        }
        assert!(Payloads::new()
            .apply(&[set("Remote Control", &[("Active", "false")])], at)
            .is_ok());
    }

    #[test]
    fn start_actions_for_sensors_read_back_as_the_same_sensors() {
        let mut p = Payloads::new();
        p.apply(&start_actions(&["camera".into()]), at).unwrap();
        assert_eq!(p.sensors(), vec!["camera"]);
        assert!(p.into_notes().is_empty());
    }
}
