//! Fuzz the XTF reader with arbitrary bytes: the file header, the packet chain, single packets.
//! Invariants: nothing panics, iteration ends, and every decoded ping fits in the bytes it came from.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// A real 1024-byte file header (two 2-byte channels, port and starboard), so that inputs past the
/// first byte reach the packet decoder instead of failing the header's checks.
fn real_header() -> Vec<u8> {
    let mut h = vec![0u8; xtf::FILE_HEADER_LEN];
    h[0] = xtf::FILE_FORMAT;
    h[166] = 2;
    for (i, kind) in [1u8, 2].iter().enumerate() {
        let at = xtf::CHANNEL_INFO_OFFSET + i * xtf::CHANNEL_INFO_LEN;
        h[at] = *kind;
        h[at + 6] = 2;
    }
    h
}

fn check(bytes: &[u8]) {
    let _ = xtf::FileHeader::required_len(bytes);
    let Ok(reader) = xtf::XtfReader::new(bytes) else {
        return;
    };
    let mut packets = 0usize;
    for packet in reader.packets() {
        packets += 1;
        assert!(
            packets <= bytes.len() / xtf::PACKET_START_LEN + 1,
            "the chain ends"
        );
        if let Ok(xtf::Packet::Sonar(ping)) = packet {
            let sample_bytes: usize = ping.channels.iter().map(|c| c.samples.len()).sum();
            assert!(ping.offset + ping.header.start.len <= bytes.len());
            assert!(sample_bytes <= ping.header.start.len);
            for c in &ping.channels {
                assert_eq!(c.near_to_far().len(), c.samples.len());
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    if mode & 1 == 1 {
        // Packets after a valid header (and a 0xFACE magic if asked), to reach the ping decoder.
        let mut bytes = real_header();
        if mode & 2 == 2 {
            bytes.extend_from_slice(&xtf::MAGIC.to_le_bytes());
        }
        bytes.extend_from_slice(rest);
        check(&bytes);
        if let Ok(header) = xtf::FileHeader::parse(&bytes) {
            let _ = xtf::decode_packet(&header, &bytes[xtf::FILE_HEADER_LEN..], 0);
        }
    } else {
        check(rest);
    }
    let _ = xtf::packet_start(rest, 0);
});
