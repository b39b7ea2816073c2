//! Property tests: every message type round-trips in both byte orders with arbitrary field values
//! (nested lists included), and no input of any shape makes the decoder or LSF reader panic.

use imc::testgen::Gen;
use imc::*;
use proptest::prelude::*;

/// Structural equality that treats NaN as equal to NaN (Debug prints both as "NaN"); the byte
/// comparisons beside it catch any payload difference.
fn same(a: &Packet, b: &Packet) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// A little-endian packet with any id and payload bytes, with a correct CRC.
fn framed(mgid: u16, payload: &[u8]) -> Vec<u8> {
    let mut b = vec![0x54, 0xFE];
    b.extend_from_slice(&mgid.to_le_bytes());
    b.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    b.extend_from_slice(&[0; 14]);
    b.extend_from_slice(payload);
    let crc = crc16(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

#[test]
fn the_generator_covers_every_known_type() {
    let mut g = Gen::new(1);
    for &id in Message::KNOWN_IDS {
        let p = g.packet_of(id).unwrap();
        assert_eq!(p.message.id(), id);
        assert_eq!(Message::name_of(id), Some(p.message.name()));
    }
    assert_eq!(Message::KNOWN_IDS.len(), 43);
    assert!(
        Message::KNOWN_IDS.windows(2).all(|w| w[0] < w[1]),
        "ids ascending"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn every_message_type_round_trips_little_endian(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        for &id in Message::KNOWN_IDS {
            let packet = g.packet_of(id).unwrap();
            let bytes = encode(&packet).unwrap();
            prop_assert_eq!(&bytes[..2], &[0x54, 0xFE]);
            let back = decode(&bytes).unwrap();
            prop_assert!(same(&back, &packet), "{:?} != {:?}", back, packet);
            prop_assert_eq!(&encode(&back).unwrap(), &bytes);
            let payload = payload_bytes(&packet.message).unwrap();
            prop_assert_eq!(&payload[..], &encode(&packet).unwrap()[HEADER_LEN..bytes.len() - FOOTER_LEN]);
        }
    }

    #[test]
    fn every_message_type_round_trips_big_endian(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        for &id in Message::KNOWN_IDS {
            let packet = g.packet_of(id).unwrap();
            let be = encode_with_order(&packet, ByteOrder::Big).unwrap();
            prop_assert_eq!(&be[..2], &[0xFE, 0x54]);
            let back = decode(&be).unwrap();
            prop_assert!(same(&back, &packet));
            prop_assert_eq!(encode(&back).unwrap(), encode(&packet).unwrap());
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = decode(&bytes);
        let _ = decode_header(&bytes);
        let _ = packet_len(&bytes);
        for _ in split_packets(&bytes) {}
        for _ in LsfReader::new(&bytes[..]) {}
        for _ in LsfReader::gz(&bytes[..]) {}
    }

    #[test]
    fn arbitrary_payloads_behind_a_valid_crc_never_panic(
        idx in 0..Message::KNOWN_IDS.len(),
        payload in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        let bytes = framed(Message::KNOWN_IDS[idx], &payload);
        if let Ok(p) = decode(&bytes) {
            // Whatever decodes re-encodes to the same bytes.
            let mut again = encode(&p).unwrap();
            again[6..20].copy_from_slice(&bytes[6..20]);
            let crc = crc16(&again[..again.len() - 2]);
            let n = again.len();
            again[n - 2..].copy_from_slice(&crc.to_le_bytes());
            prop_assert_eq!(again, bytes);
        }
    }

    #[test]
    fn every_truncation_is_an_error(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let packet = g.packet();
        let bytes = encode(&packet).unwrap();
        for cut in 0..bytes.len() {
            let is_truncated = matches!(decode(&bytes[..cut]), Err(DecodeError::Truncated { .. }));
            prop_assert!(is_truncated);
        }
    }

    #[test]
    fn every_single_bit_flip_is_detected(seed in any::<u64>()) {
        let mut g = Gen::new(seed);
        let packet = g.packet();
        let bytes = encode(&packet).unwrap();
        let mut flipped = bytes.clone();
        for bit in 0..bytes.len() * 8 {
            flipped[bit / 8] ^= 1 << (bit % 8);
            prop_assert!(decode(&flipped).is_err(), "bit {} flip went unnoticed", bit);
            flipped[bit / 8] ^= 1 << (bit % 8);
        }
    }

    #[test]
    fn random_corruption_never_panics(seed in any::<u64>(), flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8)) {
        let mut g = Gen::new(seed);
        let packet = g.packet();
        let mut bytes = encode(&packet).unwrap();
        for (at, x) in flips {
            let n = bytes.len();
            bytes[at % n] ^= x;
        }
        let _ = decode(&bytes);
        // Re-seal the CRC so the field decoders see the corruption too.
        let n = bytes.len();
        let crc = crc16(&bytes[..n - 2]);
        bytes[n - 2..].copy_from_slice(&crc.to_le_bytes());
        let _ = decode(&bytes);
    }
}
