//! LSF logs written by Rust read back by Rust, plain and gzip'd; errors carry byte offsets.

use imc::testgen::Gen;
use imc::*;

fn start_header() -> Header {
    Header {
        timestamp: 1_700_000_000.0,
        src: 0x2001,
        src_ent: 0,
        dst: ADDRESS_NULL,
        dst_ent: ENTITY_UNKNOWN,
    }
}

fn some_packets() -> Vec<Packet> {
    let mut g = Gen::new(9);
    Message::KNOWN_IDS
        .iter()
        .map(|&id| g.packet_of(id).unwrap())
        .collect()
}

fn write_plain(packets: &[Packet]) -> Vec<u8> {
    let mut w = LsfWriter::start(Vec::new(), start_header(), "log").unwrap();
    for p in packets {
        w.write(p).unwrap();
    }
    w.into_inner().unwrap()
}

fn same(a: &Packet, b: &Packet) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn a_log_starts_with_logging_control_started() {
    let bytes = write_plain(&[]);
    let first = LsfReader::new(&bytes[..]).next().unwrap().unwrap();
    assert_eq!(
        first.message,
        Message::LoggingControl(LoggingControl {
            op: LoggingOp::STARTED,
            name: "log".into()
        })
    );
    assert_eq!(first.header, start_header());
}

#[test]
fn plain_log_reads_back_every_packet_in_order() {
    let packets = some_packets();
    let bytes = write_plain(&packets);
    let read: Vec<Packet> = LsfReader::new(&bytes[..]).map(|r| r.unwrap()).collect();
    assert_eq!(read.len(), packets.len() + 1);
    for (a, b) in read[1..].iter().zip(&packets) {
        assert!(same(a, b));
    }
}

#[test]
fn gzip_log_reads_back_every_packet_in_order() {
    let packets = some_packets();
    let mut w = LsfWriter::start_gz(Vec::new(), start_header(), "log").unwrap();
    for p in &packets {
        w.write(p).unwrap();
    }
    let gz = w.finish_gz().unwrap();
    assert_eq!(&gz[..2], &[0x1F, 0x8B], "gzip magic");
    let read: Vec<Packet> = LsfReader::gz(&gz[..]).map(|r| r.unwrap()).collect();
    assert_eq!(read.len(), packets.len() + 1);
    for (a, b) in read[1..].iter().zip(&packets) {
        assert!(same(a, b));
    }
}

#[test]
fn a_corrupt_record_is_reported_at_its_offset_and_reading_goes_on() {
    let packets = vec![
        Packet::new(start_header(), Heartbeat {}),
        Packet::new(start_header(), Abort {}),
    ];
    let mut bytes = write_plain(&packets);
    let started_len = packet_len(&bytes).unwrap();
    bytes[started_len + 21] ^= 0xFF; // the Heartbeat's CRC
    let items: Vec<_> = LsfReader::new(&bytes[..]).collect();
    assert_eq!(items.len(), 3);
    match &items[1] {
        Err(LsfError::Decode {
            offset,
            error: DecodeError::BadCrc { .. },
        }) => assert_eq!(*offset, started_len as u64),
        other => panic!("expected a bad CRC at the second record, got {other:?}"),
    }
    assert_eq!(items[2].as_ref().unwrap().message, Message::Abort(Abort {}));
}

#[test]
fn a_cut_off_last_record_is_reported_at_its_offset_and_ends_the_log() {
    let bytes = write_plain(&[Packet::new(start_header(), EstimatedState::default())]);
    let cut = &bytes[..bytes.len() - 30];
    let items: Vec<_> = LsfReader::new(cut).collect();
    assert_eq!(items.len(), 2);
    let started_len = packet_len(&bytes).unwrap() as u64;
    match &items[1] {
        Err(LsfError::Decode {
            offset,
            error:
                DecodeError::Truncated {
                    needed: 110,
                    available: 80,
                },
        }) => {
            assert_eq!(*offset, started_len)
        }
        other => panic!("expected a truncated record, got {other:?}"),
    }
    let e = items[1].as_ref().unwrap_err().to_string();
    assert!(e.contains(&format!("byte {started_len}")), "{e}");
}

#[test]
fn garbage_between_records_ends_the_log_with_a_bad_sync() {
    let mut bytes = write_plain(&[]);
    let at = bytes.len() as u64;
    bytes.extend_from_slice(&[0u8; 40]);
    let items: Vec<_> = LsfReader::new(&bytes[..]).collect();
    assert_eq!(items.len(), 2);
    assert!(
        matches!(&items[1], Err(LsfError::Decode { offset, error: DecodeError::BadSync { .. } }) if *offset == at)
    );
}

#[test]
fn a_big_endian_record_in_a_log_is_read() {
    let mut bytes = write_plain(&[]);
    let be = encode_with_order(&Packet::new(start_header(), Abort {}), ByteOrder::Big).unwrap();
    bytes.extend_from_slice(&be);
    let items: Vec<_> = LsfReader::new(&bytes[..]).map(|r| r.unwrap()).collect();
    assert_eq!(items[1].message, Message::Abort(Abort {}));
}
