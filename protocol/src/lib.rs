//! The contract between a Kelpie vehicle and the shore: Zenoh key expressions and the JSON
//! messages published or queried on them.
//!
//! It also holds the part of the contract both sides check (`mission`: a vehicle's limits and the
//! validation of plans against them), so the shore refuses what the vehicle would refuse.
//!
//! This crate knows nothing of Zenoh sessions, HTTP or the vehicle's internals. Every message is
//! a JSON object carrying `"schema"` (the version of this contract) and `"kind"` (which message it
//! is), so a decoder can reject foreign or out-of-date JSON with a clear error while tolerating
//! unknown extra fields added by newer senders.

pub mod codec;
pub mod farm_layout;
pub mod geo;
pub mod keys;
pub mod messages;
pub mod mission;
pub mod preview;
pub mod profile;
pub mod replay;
pub mod sonar;

pub use codec::{decode, encode, DecodeError, Message, SCHEMA_VERSION};
pub use messages::*;
pub use preview::*;
pub use profile::*;
pub use sonar::*;
