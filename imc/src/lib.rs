//! IMC (Inter-Module Communication, LSTS) codec, sans-IO: the 20-byte header, CRC-16/ARC footer,
//! the message subset Kelpie's Neptus bridge needs, plan MD5s and LSF logs. Bytes in, values out:
//! no sockets, clocks or threads, and no knowledge of Kelpie. It never panics on input.
//!
//! Written by hand from the wire facts in the project's `imc.md` (IMC 5.4.x); IMC.xml is used only
//! by the tests' peers.
//!
//! ```
//! use imc::*;
//!
//! // A console uploads a plan; the vehicle answers with its summary.
//! let spec = PlanSpecification { plan_id: "line-3".into(), ..Default::default() };
//! let console = Header { timestamp: 1.7e9, src: 0x4001, src_ent: 0xFF, dst: 0x2001, dst_ent: 0xFF };
//! let set = PlanDB {
//!     r#type: RequestType::REQUEST,
//!     op: PlanDbOp::SET,
//!     request_id: 7,
//!     plan_id: "line-3".into(),
//!     arg: Some(Box::new(spec.clone().into())),
//!     info: String::new(),
//! };
//! let bytes = encode(&Packet::new(console, set))?;
//!
//! let packet = decode(&bytes)?;
//! let Message::PlanDB(req) = packet.message else { unreachable!() };
//! assert_eq!(req.op, PlanDbOp::SET);
//! let info = plan_info(&spec, 1.7e9, 0x2001, "kelpie-1")?;
//! let reply = PlanDB { r#type: RequestType::SUCCESS, arg: Some(Box::new(info.into())), ..req };
//! assert!(encode(&Packet::new(Header { src: 0x2001, dst: 0x4001, ..console }, reply)).is_ok());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[macro_use]
mod macros;

mod crc16;
mod error;
mod field;
mod header;
mod lsf;
mod md5;
mod messages;
mod packet;
mod wire;

#[cfg(feature = "testgen")]
pub mod testgen;

pub use crate::crc16::crc16;
pub use crate::error::{DecodeError, EncodeError, FieldError};
pub use crate::field::{FieldValue, MessageView, MAX_NESTING_DEPTH, NULL_MESSAGE_ID};
pub use crate::header::{
    decode_header, Header, WireHeader, ADDRESS_ANNOUNCE, ADDRESS_BROADCAST, ADDRESS_NULL,
    ENTITY_SYSTEM, ENTITY_UNKNOWN, FOOTER_LEN, HEADER_LEN, MAX_PACKET_LEN, MAX_PAYLOAD_LEN, SYNC,
    SYNC_SWAPPED,
};
pub use crate::lsf::{LsfError, LsfReader, LsfWriter};
pub use crate::md5::{plan_db_md5, plan_db_state, plan_info, plan_md5};
pub use crate::messages::*;
pub use crate::packet::{
    decode, decode_payload, decode_prefix, encode, encode_with_order, packet_len, payload_bytes,
    split_packets, Packet, Packets,
};
pub use crate::wire::ByteOrder;
