//! Fuzz the protocol's decoders with arbitrary bytes: every message type and the key parser.
//! Invariants: nothing panics, and whatever decodes re-encodes to bytes that decode again.
#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    common::decode_all(data);
});
