//! The test vectors of imc.md: exact bytes for Heartbeat (LE), Abort (BE), a PlanControl STOP
//! payload, the size of EstimatedState and the CRC check value.

use imc::*;

fn hex(s: &str) -> Vec<u8> {
    let digits: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    (0..digits.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&digits[i..i + 2], 16).unwrap())
        .collect()
}

const HEARTBEAT_LE: &str = "54fe 9600 0000 00002040fc54d941 0108 00 0140 ff 6aa3";
const ABORT_BE: &str = "fe54 0226 0000 41dac7904be0b82b 4001 ff 0801 ff 54c3";

fn heartbeat_header() -> Header {
    Header {
        timestamp: 1_700_000_000.5,
        src: 0x0801,
        src_ent: 0,
        dst: 0x4001,
        dst_ent: 0xFF,
    }
}

#[test]
fn crc_check_value_is_0xbb3d() {
    assert_eq!(crc16(b"123456789"), 0xBB3D);
}

#[test]
fn heartbeat_encodes_to_the_reference_bytes() {
    let bytes = encode(&Packet::new(heartbeat_header(), Heartbeat {})).unwrap();
    assert_eq!(bytes, hex(HEARTBEAT_LE));
    assert_eq!(bytes.len(), 22);
}

#[test]
fn heartbeat_reference_bytes_decode() {
    let packet = decode(&hex(HEARTBEAT_LE)).unwrap();
    assert_eq!(packet, Packet::new(heartbeat_header(), Heartbeat {}));
}

#[test]
fn big_endian_abort_decodes_with_every_field_swapped() {
    let bytes = hex(ABORT_BE);
    let head = decode_header(&bytes).unwrap();
    assert_eq!(head.byte_order, ByteOrder::Big);
    assert_eq!(head.mgid, 550);
    assert_eq!(head.size, 0);
    let packet = decode(&bytes).unwrap();
    assert_eq!(packet.message, Message::Abort(Abort {}));
    assert_eq!(packet.header.src, 0x4001);
    assert_eq!(packet.header.src_ent, 0xFF);
    assert_eq!(packet.header.dst, 0x0801);
    assert_eq!(packet.header.dst_ent, 0xFF);
    assert_eq!(packet.header.timestamp.to_bits(), 0x41da_c790_4be0_b82b);
}

#[test]
fn big_endian_abort_is_reproduced_by_the_big_endian_writer() {
    let packet = decode(&hex(ABORT_BE)).unwrap();
    assert_eq!(
        encode_with_order(&packet, ByteOrder::Big).unwrap(),
        hex(ABORT_BE)
    );
    // ...and re-encoded little-endian it is the same packet.
    assert_eq!(decode(&encode(&packet).unwrap()).unwrap(), packet);
}

#[test]
fn plan_control_stop_payload_matches_reference() {
    let stop = PlanControl {
        r#type: RequestType::REQUEST,
        op: PlanControlOp::STOP,
        request_id: 9,
        plan_id: String::new(),
        flags: 0,
        arg: None,
        info: String::new(),
    };
    let payload = payload_bytes(&stop.into()).unwrap();
    assert_eq!(payload, hex("00 01 0900 0000 0000 ffff 0000"));
    assert_eq!(payload.len(), 12);
}

#[test]
fn estimated_state_is_110_bytes_with_88_of_payload() {
    let packet = Packet::new(Header::default(), EstimatedState::default());
    assert_eq!(encode(&packet).unwrap().len(), 110);
    assert_eq!(payload_bytes(&packet.message).unwrap().len(), 88);
}
