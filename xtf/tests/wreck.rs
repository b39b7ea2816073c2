//! The reader on a real recording: CIDCO's Iver2 pass over the Scotsman wreck (OpenSidescan test
//! data, MIT, vendored in `testdata/sidescan/xtf/` with its notice). Every ping, every field the
//! file fills, its ground-truth hit, and truncations of the real bytes.

use std::path::PathBuf;
use xtf::*;

fn testdata(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../testdata/sidescan/xtf")
        .join(name)
}

fn wreck() -> Vec<u8> {
    let path = testdata("scotsman-iver2.xtf");
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

#[test]
fn the_file_header_describes_a_two_channel_600_khz_sidescan() {
    let bytes = wreck();
    let h = FileHeader::parse(&bytes).unwrap();
    assert_eq!(h.len, 1024);
    assert_eq!(h.sonar_channels, 2);
    assert_eq!(h.bathymetry_channels, 0);
    assert_eq!(h.recording_program, "SEASCAN");
    assert_eq!(h.sonar_name, "HDS");
    assert_eq!(h.nav_units, NavUnits::DEGREES);
    assert_eq!(h.channels.len(), 2);
    let (port, stbd) = (&h.channels[0], &h.channels[1]);
    assert_eq!((port.kind, port.name.as_str()), (ChannelType::PORT, "PORT"));
    assert_eq!(
        (stbd.kind, stbd.name.as_str()),
        (ChannelType::STARBOARD, "STARBOARD")
    );
    for c in &h.channels {
        assert_eq!(c.bytes_per_sample, 2);
        assert_eq!(c.unipolar, 1);
        assert_eq!(c.sample_format, 3, "X41 SampleFormat: 2-byte integers");
        assert_eq!(c.frequency_khz, 600.0);
        assert_eq!(c.volt_scale, 5.0);
    }
    assert_eq!(FileHeader::required_len(&bytes[..1024]), Ok(1024));
}

#[test]
fn every_ping_is_read_461_pings_of_two_1024_sample_channels_at_30_m() {
    let bytes = wreck();
    let reader = XtfReader::new(&bytes).unwrap();
    let packets: Vec<_> = reader.packets().collect::<Result<_, _>>().unwrap();
    assert_eq!(
        packets.len(),
        461,
        "every packet of the file is a sonar ping"
    );
    let pings = reader.all_pings().unwrap();
    assert_eq!(pings.len(), 461);
    let mut offset = 1024;
    for (i, ping) in pings.iter().enumerate() {
        assert_eq!(
            ping.offset,
            offset,
            "ping {i} starts where ping {} ended",
            i.max(1) - 1
        );
        assert_eq!(ping.header.start.len, 4480);
        assert_eq!(ping.header.start.packet_type, PacketType::SONAR);
        assert_eq!(ping.header.ping_number as usize, i);
        assert_eq!(ping.channels.len(), 2);
        for (n, ch) in ping.channels.iter().enumerate() {
            assert_eq!(usize::from(ch.header.channel_number), n);
            assert_eq!(ch.samples.len(), 1024);
            assert!(matches!(ch.samples, Samples::U16(_)));
            assert!(
                (ch.header.slant_range_m - 30.0).abs() < 0.05,
                "{}",
                ch.header.slant_range_m
            );
            assert_eq!(ch.header.frequency_khz, 600);
            let mps = ch.metres_per_sample().unwrap();
            assert!((mps - 30.0 / 1024.0).abs() < 1e-4);
            assert!((ch.header.seconds_per_ping - 0.04).abs() < 1e-3);
        }
        assert_eq!(ping.channels[0].kind, ChannelType::PORT);
        assert_eq!(ping.channels[1].kind, ChannelType::STARBOARD);
        offset += 4480;
    }
    assert_eq!(offset, bytes.len(), "the last ping ends the file");
}

/// Figures from an independent read of the same bytes (numpy `frombuffer` at the offsets the file
/// layout gives: 1024 + 4480 x ping + 256 + 64, and + 2048 + 64 for starboard).
#[test]
fn the_samples_are_those_an_independent_reader_sees() {
    let bytes = wreck();
    let pings = XtfReader::new(&bytes).unwrap().all_pings().unwrap();
    let sum = |ch: usize| -> u64 {
        pings
            .iter()
            .map(|p| p.channels[ch].samples.to_f64().iter().sum::<f64>() as u64)
            .sum()
    };
    assert_eq!(sum(0), 3_898_453_472);
    assert_eq!(sum(1), 3_570_551_906);
    let Samples::U16(first) = &pings[0].channels[0].samples else {
        panic!("2-byte samples")
    };
    assert_eq!(first[..4], [91, 8460, 17597, 17573]);
    let Samples::U16(last) = &pings[460].channels[0].samples else {
        panic!("2-byte samples")
    };
    assert_eq!(
        last[1020..],
        [32767; 4],
        "the port samples nearest nadir saturate"
    );
    let Samples::U16(hit) = &pings[281].channels[1].samples else {
        panic!("2-byte samples")
    };
    assert_eq!(hit[135..141], [122, 234, 173, 111, 78, 152]);
}

#[test]
fn times_run_forward_through_the_minute_and_the_auv_dives_north_along_the_wreck() {
    let bytes = wreck();
    let pings = XtfReader::new(&bytes).unwrap().all_pings().unwrap();
    let first = pings[0].header.time;
    assert_eq!(
        (
            first.year,
            first.month,
            first.day,
            first.hour,
            first.minute,
            first.second
        ),
        (2013, 9, 10, 21, 13, 8)
    );
    let last = pings[460].header.time;
    assert_eq!((last.hour, last.minute, last.second), (21, 14, 0));
    for w in pings.windows(2) {
        assert!(w[1].header.time.seconds_of_day() >= w[0].header.time.seconds_of_day());
    }
    // From ping 1 on (ping 0 has none) the Iver2's navigation is in both the ship and the sensor
    // fields: off Rimouski, diving from 14 m to 23 m at about 2 knots, nose down.
    assert_eq!(pings[0].header.sensor, SensorNav::default());
    assert_eq!(pings[0].header.ship, ShipNav::default());
    for p in &pings {
        assert_eq!(p.header.sound_velocity, 750.0);
    }
    for p in &pings[1..] {
        let s = &p.header.sensor;
        let ship = &p.header.ship;
        assert_eq!((ship.y, ship.x, ship.speed_kn), (s.y, s.x, s.speed_kn));
        assert_eq!(ship.gyro_deg, s.heading_deg);
        assert!(
            (48.445..48.446).contains(&s.y) && (-68.829..-68.827).contains(&s.x),
            "{s:?}"
        );
        assert!((14.0..23.5).contains(&s.depth_m) && (2.5..11.5).contains(&s.altitude_m));
        assert!((1.5..2.3).contains(&s.speed_kn) && (-23.0..3.2).contains(&s.pitch_deg));
        assert!((330.0..360.0).contains(&s.heading_deg), "{}", s.heading_deg);
    }
    let (a, b) = (&pings[1].header.sensor, &pings[460].header.sensor);
    assert!(b.y > a.y && b.depth_m > a.depth_m + 8.0 && b.altitude_m < a.altitude_m - 8.0);
}

#[test]
fn port_is_stored_far_to_near_so_near_to_far_reverses_it() {
    let bytes = wreck();
    let pings = XtfReader::new(&bytes).unwrap().all_pings().unwrap();
    let (mut port_near, mut port_far, mut stbd_near) = (0.0, 0.0, 0.0);
    for p in &pings {
        let port = p.channel(ChannelType::PORT).unwrap();
        let stored = port.samples.to_f64();
        let flipped = port.near_to_far();
        assert_eq!(flipped.first(), stored.last());
        let stbd = p.channel(ChannelType::STARBOARD).unwrap().near_to_far();
        assert_eq!(
            stbd,
            p.channels[1].samples.to_f64(),
            "starboard is kept as stored"
        );
        port_near += flipped[20..120].iter().sum::<f64>();
        port_far += flipped[900..].iter().sum::<f64>();
        stbd_near += stbd[20..120].iter().sum::<f64>();
    }
    // Nearest the vehicle (past the transmit pulse's first samples) is the dark water column on
    // both sides; the far field is seabed.
    assert!(port_far > 10.0 * port_near, "{port_far} vs {port_near}");
    assert!((port_near / stbd_near - 1.0).abs() < 3.0);
}

/// OpenSidescan's ground truth `channel sample ping` = `1 138 281`. It is not on a bright pixel:
/// the sample there is water column. It sits at the near edge of the starboard return (the seabed
/// and the wreck on it, which OpenSidescan's detector boxes as one object): within 25 samples
/// farther out, every ping around it rises above twice its median.
#[test]
fn the_wreck_ground_truth_lies_at_the_near_edge_of_a_strong_starboard_return() {
    let hits = std::fs::read_to_string(testdata("scotsman-iver2.xtf.hits")).unwrap();
    let v: Vec<usize> = hits
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let (channel, sample, ping) = (v[0], v[1], v[2]);
    assert_eq!((channel, sample, ping), (1, 138, 281));

    let bytes = wreck();
    let pings = XtfReader::new(&bytes).unwrap().all_pings().unwrap();
    let row = |p: usize| pings[p].channels[channel].samples.to_f64();
    let here = row(ping);
    let med = median(&here);
    assert!(
        here[sample] < 0.1 * med,
        "the hit's own sample {} vs ping median {med}: water column",
        here[sample]
    );
    for p in ping - 5..=ping + 5 {
        let r = row(p);
        let m = median(&r);
        let edge = (sample..sample + 25)
            .find(|&i| r[i..i + 5].iter().sum::<f64>() / 5.0 > 2.0 * m)
            .unwrap_or_else(|| panic!("ping {p}: no strong return within 25 samples of the hit"));
        assert!(edge > sample, "ping {p}: the return starts beyond the hit");
    }
    // The wreck itself, farther out on the same pings, is the brightest part of the file.
    let wreck_block: Vec<f64> = (200..350).flat_map(|p| row(p)[200..400].to_vec()).collect();
    let all: Vec<f64> = (0..pings.len()).flat_map(row).collect();
    assert!(median(&wreck_block) > 1.5 * median(&all));
}

#[test]
fn a_cut_file_reads_up_to_the_cut_then_says_where() {
    let bytes = wreck();
    for cut in [
        1024 + 4480 * 10 + 1,
        1024 + 4480 * 100 + 300,
        bytes.len() - 1,
    ] {
        let reader = XtfReader::new(&bytes[..cut]).unwrap();
        let results: Vec<_> = reader.packets().collect();
        let whole = (cut - 1024) / 4480;
        assert_eq!(results.len(), whole + 1);
        assert!(results[..whole].iter().all(|r| r.is_ok()));
        let err = results[whole].as_ref().unwrap_err();
        let at = 1024 + whole * 4480;
        match err {
            XtfError::Truncated { offset, .. } => assert_eq!(*offset, at),
            other => panic!("cut at {cut}: {other}"),
        }
        assert!(err.to_string().contains(&at.to_string()), "{err}");
    }
    let err = XtfReader::new(&bytes[..1000]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "truncated file header at byte 0: needs 1024 bytes, 1000 left"
    );
}

#[test]
fn a_broken_link_in_the_packet_chain_is_named_and_ends_the_reading() {
    let mut bytes = wreck();
    let at = 1024 + 4480 * 7;
    bytes[at] ^= 0xFF; // ping 7 loses its magic number
    let reader = XtfReader::new(&bytes).unwrap();
    let results: Vec<_> = reader.packets().collect();
    assert_eq!(results.len(), 8);
    assert_eq!(
        results[7].as_ref().unwrap_err(),
        &XtfError::BadMagic {
            offset: at,
            found: 0xFA31
        }
    );

    let mut bytes = wreck();
    let len_at = 1024 + 4480 * 3 + 10;
    bytes[len_at..len_at + 4].copy_from_slice(&4000u32.to_le_bytes()); // shorter than its samples
    let err = XtfReader::new(&bytes).unwrap().all_pings().unwrap_err();
    assert!(
        matches!(err, XtfError::SamplesOverrun { channel: 1, .. }),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with("sonar ping at byte 14464: channel 1"),
        "{err}"
    );
}
