//! What both targets check of one input: every message type's decoder and the key parser.
// Each target uses part of this module.
#![allow(dead_code)]

use protocol::codec::decode_value;
use protocol::{
    decode, encode, BtSnapshot, Command, CommandAck, DecodeError, FarmMap, Message, MissionPlan,
    MissionPut, MissionReply, MissionStatus, Telemetry, VehicleEvent,
};
use serde_json::Value;

/// Whatever decodes re-encodes to bytes that decode again as the same kind of message.
fn again<M: Message>(decoded: Result<M, DecodeError>) {
    if let Ok(message) = decoded {
        let bytes = encode(&message);
        if let Err(e) = decode::<M>(&bytes) {
            panic!("a decoded {} does not decode after encoding: {e}", M::KIND);
        }
    }
}

/// Decode `bytes` as every message the vehicle and the shore exchange (the bytes once through
/// `decode`, the parsed JSON through `decode_value` for the other kinds).
pub fn decode_all(bytes: &[u8]) {
    again(decode::<Telemetry>(bytes));
    if let Ok(value) = serde_json::from_slice::<Value>(bytes) {
        again(decode_value::<MissionStatus>(value.clone()));
        again(decode_value::<FarmMap>(value.clone()));
        again(decode_value::<VehicleEvent>(value.clone()));
        again(decode_value::<BtSnapshot>(value.clone()));
        again(decode_value::<Command>(value.clone()));
        again(decode_value::<CommandAck>(value.clone()));
        again(decode_value::<MissionReply>(value.clone()));
        if let Ok(put) = decode_value::<MissionPut>(value.clone()) {
            let _ = put.plan.content_hash();
            again::<MissionPut>(Ok(put));
        }
        if let Ok(plan) = serde_json::from_value::<MissionPlan>(value) {
            let _ = plan.content_hash();
        }
    }
    if let Ok(text) = std::str::from_utf8(bytes) {
        if let Some((id, topic)) = protocol::keys::parse_vehicle_key(text) {
            let key = protocol::keys::vehicle_key(id, topic).expect("a parsed id is valid");
            assert_eq!(key, text, "a parsed key prints back the same");
        }
    }
}

/// Decode `value` as the message of kind `M` (already carrying the envelope).
pub fn decode_as<M: Message>(value: Value) {
    again(decode_value::<M>(value));
}
