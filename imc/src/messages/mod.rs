//! The message subset: one struct per IMC message, the [`Message`] enum over all of them, and the
//! [`Maneuver`] enum for plan maneuvers. Nothing here knows about sockets, clocks or Kelpie.

mod comms;
mod devices;
mod entity;
mod maneuvers;
mod map;
mod params;
mod plan;
mod sensing;

pub use comms::*;
pub use devices::*;
pub use entity::*;
pub use maneuvers::*;
pub use map::*;
pub use params::*;
pub use plan::*;
pub use sensing::*;

use crate::error::{DecodeError, EncodeError, FieldError};
use crate::field::{
    nested_depth_for_decode, nested_depth_for_encode, view_of, Field, FieldValue, Fields,
    MessageView, NULL_MESSAGE_ID,
};
use crate::wire::{Reader, Writer};

/// A message type of the subset: its IMC id and name.
pub trait MessageType {
    /// IMC message id (the header's `mgid`).
    const ID: u16;
    /// IMC abbreviation, e.g. "EstimatedState".
    const NAME: &'static str;
}

macro_rules! message_set {
    ($($name:ident),* $(,)?) => {
        /// Any message of the subset this codec knows.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Message {
            $( #[allow(missing_docs)] $name($name), )*
        }

        impl Message {
            /// Ids of every message type the codec knows, ascending.
            pub const KNOWN_IDS: &'static [u16] = &[$( <$name as MessageType>::ID ),*];

            /// This message's IMC id.
            pub fn id(&self) -> u16 {
                match self { $( Message::$name(_) => <$name as MessageType>::ID, )* }
            }

            /// This message's IMC name.
            pub fn name(&self) -> &'static str {
                match self { $( Message::$name(_) => <$name as MessageType>::NAME, )* }
            }

            /// The name of a known message id (`None` for ids this codec does not know).
            pub fn name_of(id: u16) -> Option<&'static str> {
                match id {
                    $( x if x == <$name as MessageType>::ID => Some(<$name as MessageType>::NAME), )*
                    _ => None,
                }
            }

            /// The payload fields by IMC name, in wire order.
            pub fn fields(&self) -> Vec<(&'static str, FieldValue<'_>)> {
                match self { $( Message::$name(m) => m.field_values(), )* }
            }

            /// This message as id, name and fields.
            pub fn view(&self) -> MessageView<'_> {
                match self { $( Message::$name(m) => view_of(m), )* }
            }

            /// Reads the payload of message `id`; `None` when the id is unknown.
            pub(crate) fn read_payload(
                id: u16,
                r: &mut Reader<'_>,
                depth: usize,
            ) -> Option<Result<Message, DecodeError>> {
                match id {
                    $( x if x == <$name as MessageType>::ID => Some($name::read_fields(r, depth).map(Message::$name)), )*
                    _ => None,
                }
            }

            /// Writes the payload fields (no id, header or CRC).
            pub(crate) fn write_payload(&self, w: &mut Writer, depth: usize) -> Result<(), EncodeError> {
                match self { $( Message::$name(m) => m.write_fields(w, depth), )* }
            }

            /// A generated message of type `id` (for tests and cross-checks).
            #[cfg(feature = "testgen")]
            pub fn generate_of_id(id: u16, g: &mut crate::testgen::Gen, depth: usize) -> Option<Message> {
                match id {
                    $( x if x == <$name as MessageType>::ID =>
                        Some(Message::$name(<$name as crate::testgen::Generate>::generate(g, depth))), )*
                    _ => None,
                }
            }
        }
    };
}

message_set!(
    EntityState,
    EntityInfo,
    EntityList,
    EntityActivationState,
    LoggingControl,
    LogBookEntry,
    Heartbeat,
    Announce,
    TextMessage,
    LblBeacon,
    LblConfig,
    SonarData,
    FuelLevel,
    BeamConfig,
    RemoteActionsRequest,
    PowerChannelControl,
    EstimatedState,
    Goto,
    FollowPath,
    PathPoint,
    StationKeeping,
    VehicleState,
    Abort,
    PlanSpecification,
    PlanManeuver,
    PlanTransition,
    PlanDB,
    PlanDBState,
    PlanDBInformation,
    PlanControl,
    PlanControlState,
    PlanVariable,
    RemoteSensorInfo,
    MapFeature,
    MapPoint,
    CcuEvent,
    EntityParameter,
    EntityParameters,
    QueryEntityParameters,
    SetEntityParameters,
    SaveEntityParameters,
    PushEntityParameters,
    PopEntityParameters,
);

/// A maneuver of the subset, as carried in `PlanManeuver.data` (IMC's abstract `Maneuver` group).
#[derive(Debug, Clone, PartialEq)]
pub enum Maneuver {
    Goto(Goto),
    FollowPath(FollowPath),
    StationKeeping(StationKeeping),
}

impl Maneuver {
    /// What a field holding a maneuver requires, for error messages.
    const EXPECTED: &'static str = "a maneuver (Goto, FollowPath or StationKeeping)";

    /// IMC id of the maneuver.
    pub fn id(&self) -> u16 {
        match self {
            Maneuver::Goto(_) => Goto::ID,
            Maneuver::FollowPath(_) => FollowPath::ID,
            Maneuver::StationKeeping(_) => StationKeeping::ID,
        }
    }

    /// IMC name of the maneuver.
    pub fn name(&self) -> &'static str {
        match self {
            Maneuver::Goto(_) => Goto::NAME,
            Maneuver::FollowPath(_) => FollowPath::NAME,
            Maneuver::StationKeeping(_) => StationKeeping::NAME,
        }
    }

    fn view(&self) -> MessageView<'_> {
        match self {
            Maneuver::Goto(m) => view_of(m),
            Maneuver::FollowPath(m) => view_of(m),
            Maneuver::StationKeeping(m) => view_of(m),
        }
    }
}

impl From<Goto> for Maneuver {
    fn from(m: Goto) -> Self {
        Maneuver::Goto(m)
    }
}

impl From<FollowPath> for Maneuver {
    fn from(m: FollowPath) -> Self {
        Maneuver::FollowPath(m)
    }
}

impl From<StationKeeping> for Maneuver {
    fn from(m: StationKeeping) -> Self {
        Maneuver::StationKeeping(m)
    }
}

impl From<Maneuver> for Message {
    fn from(m: Maneuver) -> Self {
        match m {
            Maneuver::Goto(m) => Message::Goto(m),
            Maneuver::FollowPath(m) => Message::FollowPath(m),
            Maneuver::StationKeeping(m) => Message::StationKeeping(m),
        }
    }
}

impl TryFrom<Message> for Maneuver {
    type Error = Message;
    /// The maneuver inside a message, or the message back when it is not a maneuver.
    fn try_from(m: Message) -> Result<Self, Message> {
        match m {
            Message::Goto(m) => Ok(Maneuver::Goto(m)),
            Message::FollowPath(m) => Ok(Maneuver::FollowPath(m)),
            Message::StationKeeping(m) => Ok(Maneuver::StationKeeping(m)),
            other => Err(other),
        }
    }
}

/// Inline maneuver: u16 id + payload, 65535 = none; known non-maneuvers are rejected.
impl Field for Option<Maneuver> {
    fn put(&self, w: &mut Writer, depth: usize) -> Result<(), EncodeError> {
        let Some(m) = self else {
            w.u16(NULL_MESSAGE_ID);
            return Ok(());
        };
        let inner = nested_depth_for_encode(depth)?;
        w.u16(m.id());
        match m {
            Maneuver::Goto(m) => m.write_fields(w, inner),
            Maneuver::FollowPath(m) => m.write_fields(w, inner),
            Maneuver::StationKeeping(m) => m.write_fields(w, inner),
        }
    }

    fn get(r: &mut Reader<'_>, depth: usize) -> Result<Self, DecodeError> {
        let id = r.u16()?;
        if id == NULL_MESSAGE_ID {
            return Ok(None);
        }
        let inner = nested_depth_for_decode(depth)?;
        let m = match id {
            Goto::ID => Maneuver::Goto(Goto::read_fields(r, inner)?),
            FollowPath::ID => Maneuver::FollowPath(FollowPath::read_fields(r, inner)?),
            StationKeeping::ID => Maneuver::StationKeeping(StationKeeping::read_fields(r, inner)?),
            other => {
                return Err(DecodeError::field(match Message::name_of(other) {
                    Some(found) => FieldError::WrongInner {
                        expected: Maneuver::EXPECTED,
                        found,
                    },
                    None => FieldError::UnknownInner { id: other },
                }))
            }
        };
        Ok(Some(m))
    }

    fn value(&self) -> FieldValue<'_> {
        FieldValue::Message(self.as_ref().map(Maneuver::view))
    }
}

#[cfg(feature = "testgen")]
impl crate::testgen::Generate for Maneuver {
    fn generate(g: &mut crate::testgen::Gen, depth: usize) -> Self {
        match g.below(3) {
            0 => Maneuver::Goto(Goto::generate(g, depth)),
            1 => Maneuver::FollowPath(FollowPath::generate(g, depth)),
            _ => Maneuver::StationKeeping(StationKeeping::generate(g, depth)),
        }
    }
}
