//! Property tests: files written here from random parameters read back exactly; no input of any
//! shape (random bytes, truncations, bit flips of real and written files) makes the reader panic.

use proptest::prelude::*;
use xtf::*;

/// One channel of a written file: its kind, sample width (SampleFormat, BytesPerSample) and
/// the samples of each ping as u32 (cut to the width when written).
#[derive(Debug, Clone)]
struct ChanSpec {
    kind: u8,
    format: (u8, u16),
    samples: Vec<Vec<u32>>,
}

/// A packet of the written file: a ping (index into each channel's pings) or a foreign packet.
#[derive(Debug, Clone)]
enum PacketSpec {
    Ping { index: usize, padding: usize },
    Other { packet_type: u8, body: Vec<u8> },
}

fn write_file(chans: &[ChanSpec], packets: &[PacketSpec]) -> Vec<u8> {
    let n = chans.len();
    let header_len = (256 + 128 * n).div_ceil(1024).max(1) * 1024;
    let mut out = vec![0u8; header_len];
    out[0] = FILE_FORMAT;
    out[166..168].copy_from_slice(&(n as u16).to_le_bytes());
    for (i, c) in chans.iter().enumerate() {
        let at = 256 + 128 * i;
        out[at] = c.kind;
        out[at + 6..at + 8].copy_from_slice(&c.format.1.to_le_bytes());
        out[at + 74] = c.format.0;
    }
    for p in packets {
        match p {
            PacketSpec::Ping { index, padding } => {
                let mut ping = vec![0u8; 256];
                ping[0..2].copy_from_slice(&MAGIC.to_le_bytes());
                ping[4..6].copy_from_slice(&(n as u16).to_le_bytes());
                ping[28..32].copy_from_slice(&(*index as u32).to_le_bytes());
                for (ch, c) in chans.iter().enumerate() {
                    let s = &c.samples[*index];
                    let mut head = [0u8; 64];
                    head[0..2].copy_from_slice(&(ch as u16).to_le_bytes());
                    head[4..8].copy_from_slice(&30.0f32.to_le_bytes());
                    head[42..46].copy_from_slice(&(s.len() as u32).to_le_bytes());
                    ping.extend_from_slice(&head);
                    for &v in s {
                        match c.format.1 {
                            1 => ping.push(v as u8),
                            2 => ping.extend_from_slice(&(v as u16).to_le_bytes()),
                            _ => ping.extend_from_slice(&v.to_le_bytes()),
                        }
                    }
                }
                ping.extend(std::iter::repeat_n(0u8, *padding));
                let len = ping.len() as u32;
                ping[10..14].copy_from_slice(&len.to_le_bytes());
                out.extend_from_slice(&ping);
            }
            PacketSpec::Other { packet_type, body } => {
                let mut p = vec![0u8; 14];
                p[0..2].copy_from_slice(&MAGIC.to_le_bytes());
                p[2] = *packet_type;
                p.extend_from_slice(body);
                let len = p.len() as u32;
                p[10..14].copy_from_slice(&len.to_le_bytes());
                out.extend_from_slice(&p);
            }
        }
    }
    out
}

fn format_strategy() -> impl Strategy<Value = (u8, u16)> {
    prop_oneof![
        Just((0, 1)),
        Just((0, 2)),
        Just((0, 4)),
        Just((8, 1)),
        Just((3, 2)),
        Just((2, 4))
    ]
}

fn file_strategy() -> impl Strategy<Value = (Vec<ChanSpec>, Vec<PacketSpec>)> {
    (1usize..5, 1usize..5).prop_flat_map(|(channels, pings)| {
        let chan = (
            0u8..4,
            format_strategy(),
            prop::collection::vec(prop::collection::vec(any::<u32>(), 0..40), pings),
        )
            .prop_map(|(kind, format, samples)| ChanSpec {
                kind,
                format,
                samples,
            });
        let packet = prop_oneof![
            (0..pings, 0usize..70).prop_map(|(index, padding)| PacketSpec::Ping { index, padding }),
            (1u8..255, prop::collection::vec(any::<u8>(), 0..100))
                .prop_map(|(packet_type, body)| PacketSpec::Other { packet_type, body }),
        ];
        (
            prop::collection::vec(chan, channels),
            prop::collection::vec(packet, 0..8),
        )
    })
}

fn expected_samples(c: &ChanSpec, index: usize) -> Samples {
    let s = &c.samples[index];
    match c.format {
        (_, 1) => Samples::U8(s.iter().map(|&v| v as u8).collect()),
        (_, 2) => Samples::U16(s.iter().map(|&v| v as u16).collect()),
        _ => Samples::U32(s.clone()),
    }
}

/// Reads everything the reader offers from `bytes`; it must not panic, and must stop.
fn read_all(bytes: &[u8]) -> usize {
    let _ = FileHeader::required_len(bytes);
    let _ = packet_start(bytes, 0);
    let Ok(reader) = XtfReader::new(bytes) else {
        return 0;
    };
    let mut n = 0;
    for p in reader.packets() {
        n += 1;
        if let Ok(Packet::Sonar(ping)) = p {
            for c in &ping.channels {
                let _ = c.near_to_far();
                let _ = c.metres_per_sample();
            }
        }
    }
    n
}

/// The real wreck file's header and first three pings.
fn wreck_prefix() -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../testdata/sidescan/xtf/scotsman-iver2.xtf");
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bytes[..1024 + 3 * 4480].to_vec()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn a_written_file_reads_back_exactly((chans, packets) in file_strategy()) {
        let bytes = write_file(&chans, &packets);
        let reader = XtfReader::new(&bytes).unwrap();
        prop_assert_eq!(reader.header().channels.len(), chans.len());
        let read: Vec<_> = reader.packets().collect::<Result<_, _>>().unwrap();
        prop_assert_eq!(read.len(), packets.len());
        for (got, want) in read.iter().zip(&packets) {
            match (got, want) {
                (Packet::Sonar(ping), PacketSpec::Ping { index, .. }) => {
                    prop_assert_eq!(ping.header.ping_number as usize, *index);
                    prop_assert_eq!(ping.channels.len(), chans.len());
                    for (c, spec) in ping.channels.iter().zip(&chans) {
                        prop_assert_eq!(c.kind, ChannelType(spec.kind));
                        prop_assert_eq!(&c.samples, &expected_samples(spec, *index));
                        let mut near = c.samples.to_f64();
                        if spec.kind == 1 {
                            near.reverse();
                        }
                        prop_assert_eq!(c.near_to_far(), near);
                    }
                }
                (Packet::Other(raw), PacketSpec::Other { packet_type, body }) => {
                    prop_assert_eq!(raw.start.packet_type, PacketType(*packet_type));
                    prop_assert_eq!(&raw.bytes[14..], &body[..]);
                }
                (got, want) => prop_assert!(false, "read {:?} for {:?}", got, want),
            }
        }
    }

    #[test]
    fn a_truncated_file_reads_its_whole_packets_then_one_error(
        (chans, packets) in file_strategy(),
        cut in any::<prop::sample::Index>(),
    ) {
        let bytes = write_file(&chans, &packets);
        let cut = cut.index(bytes.len() + 1);
        let results: Vec<_> = match XtfReader::new(&bytes[..cut]) {
            Ok(r) => r.packets().collect(),
            Err(e) => {
                prop_assert!(matches!(e, XtfError::Truncated { .. }), "{}", e);
                return Ok(());
            }
        };
        let errors = results.iter().filter(|r| r.is_err()).count();
        prop_assert!(errors <= 1);
        if let Some(Err(e)) = results.last() {
            prop_assert!(matches!(e, XtfError::Truncated { .. }), "{}", e);
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..3000)) {
        read_all(&bytes);
        let mut as_xtf = bytes.clone();
        if let Some(b) = as_xtf.first_mut() {
            *b = FILE_FORMAT;
        }
        read_all(&as_xtf);
    }

    #[test]
    fn random_packets_after_a_real_header_never_panic(
        body in prop::collection::vec(any::<u8>(), 0..6000),
        len in any::<u32>(),
        count in any::<u16>(),
    ) {
        let mut bytes = wreck_prefix()[..1024].to_vec();
        let mut packet = vec![0xCE, 0xFA, 0, 0];
        packet.extend_from_slice(&count.to_le_bytes());
        packet.extend_from_slice(&[0; 4]);
        packet.extend_from_slice(&len.to_le_bytes());
        packet.extend_from_slice(&body);
        bytes.extend_from_slice(&packet);
        read_all(&bytes);
        let header = FileHeader::parse(&bytes).unwrap();
        let _ = decode_packet(&header, &packet, 1024);
    }

    #[test]
    fn bit_flips_in_a_real_file_never_panic(
        flips in prop::collection::vec((any::<prop::sample::Index>(), 0u8..8), 1..12),
    ) {
        let mut bytes = wreck_prefix();
        for (at, bit) in &flips {
            let i = at.index(bytes.len());
            bytes[i] ^= 1 << bit;
        }
        let n = read_all(&bytes);
        prop_assert!(n <= 1024 + 3 * 4480 / 14);
    }

    #[test]
    fn field_overwrites_in_a_real_file_never_panic(
        at in prop::sample::select(vec![0usize, 166, 168, 170, 172, 174, 256 + 6, 256 + 74, 384 + 6,
            1024, 1026, 1028, 1034, 1024 + 256, 1024 + 256 + 42, 1024 + 256 + 64 + 2048 + 42]),
        value in any::<u32>(),
    ) {
        let mut bytes = wreck_prefix();
        bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
        read_all(&bytes);
    }
}
