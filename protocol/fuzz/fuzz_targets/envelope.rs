//! Fuzz the message field decoders past the envelope check: the input after its first byte is
//! parsed as JSON; an object gets the current `schema` and the `kind` the first byte chooses (a
//! random envelope matches almost never), then is decoded as that message.
#![no_main]

use libfuzzer_sys::fuzz_target;
use protocol::{
    BtSnapshot, Command, CommandAck, FarmMap, Message, MissionPut, MissionReply, MissionStatus,
    Telemetry, VehicleEvent, SCHEMA_VERSION,
};
use serde_json::Value;

mod common;

fn with_envelope<M: Message>(mut value: Value) {
    if let Value::Object(map) = &mut value {
        map.insert("schema".into(), Value::from(SCHEMA_VERSION));
        map.insert("kind".into(), Value::from(M::KIND));
    }
    common::decode_as::<M>(value);
}

fuzz_target!(|data: &[u8]| {
    let Some((&choice, rest)) = data.split_first() else {
        return;
    };
    let Ok(value) = serde_json::from_slice::<Value>(rest) else {
        return;
    };
    match choice % 9 {
        0 => with_envelope::<Telemetry>(value),
        1 => with_envelope::<MissionStatus>(value),
        2 => with_envelope::<FarmMap>(value),
        3 => with_envelope::<VehicleEvent>(value),
        4 => with_envelope::<BtSnapshot>(value),
        5 => with_envelope::<Command>(value),
        6 => with_envelope::<CommandAck>(value),
        7 => with_envelope::<MissionPut>(value),
        _ => with_envelope::<MissionReply>(value),
    }
});
