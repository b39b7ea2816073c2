//! Fuzz `imc::decode`, the packet splitter and the LSF reader (plain and gzip) with arbitrary bytes.
//! Invariants: nothing panics, and whatever decodes re-encodes to a packet that decodes the same.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// Gives the input a correct CRC-16 footer, so the fuzzer reaches the field decoders (a random
/// footer matches one time in 65536).
fn seal_crc(data: &[u8]) -> Vec<u8> {
    let mut b = data.to_vec();
    if let Ok(len) = imc::packet_len(&b) {
        if len <= b.len() {
            let crc = imc::crc16(&b[..len - 2]);
            let order = imc::decode_header(&b)
                .map(|h| h.byte_order)
                .unwrap_or_default();
            let footer = match order {
                imc::ByteOrder::Little => crc.to_le_bytes(),
                imc::ByteOrder::Big => crc.to_be_bytes(),
            };
            b[len - 2..len].copy_from_slice(&footer);
        }
    }
    b
}

fn check_round_trip(bytes: &[u8]) {
    if let Ok(packet) = imc::decode(bytes) {
        let again = imc::encode(&packet).expect("a decoded packet re-encodes");
        let back = imc::decode(&again).expect("a re-encoded packet decodes");
        assert_eq!(format!("{back:?}"), format!("{packet:?}"));
        if bytes[0] == 0x54 {
            assert_eq!(again, bytes, "little-endian input re-encodes byte for byte");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let input = if mode & 1 == 1 {
        seal_crc(rest)
    } else {
        rest.to_vec()
    };
    check_round_trip(&input);
    let _ = imc::decode_header(&input);
    for _ in imc::split_packets(&input) {}
    for _ in imc::LsfReader::new(&input[..]) {}
    if mode & 2 == 2 {
        for _ in imc::LsfReader::gz(&input[..]) {}
    }
});
