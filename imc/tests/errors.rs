//! Every way a packet can be wrong yields the typed error that names it, never a panic.

use imc::*;

fn heartbeat() -> Vec<u8> {
    encode(&Packet::new(Header::default(), Heartbeat {})).unwrap()
}

/// A little-endian packet with any id and payload bytes, with a correct CRC.
fn framed(mgid: u16, payload: &[u8]) -> Vec<u8> {
    let mut b = vec![0x54, 0xFE];
    b.extend_from_slice(&mgid.to_le_bytes());
    b.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    b.extend_from_slice(&[0; 8]);
    b.extend_from_slice(&[0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF]);
    b.extend_from_slice(payload);
    let crc = crc16(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

fn field_error(e: DecodeError) -> (String, FieldError) {
    match e {
        DecodeError::Field { path, kind } => (path, kind),
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn short_buffer_is_truncated() {
    let b = heartbeat();
    assert_eq!(
        decode(&b[..10]),
        Err(DecodeError::Truncated {
            needed: 20,
            available: 10
        })
    );
    assert_eq!(
        decode(&b[..21]),
        Err(DecodeError::Truncated {
            needed: 22,
            available: 21
        })
    );
    assert_eq!(
        decode(&[]),
        Err(DecodeError::Truncated {
            needed: 20,
            available: 0
        })
    );
}

#[test]
fn bad_sync_is_named() {
    let mut b = heartbeat();
    b[0] = 0x12;
    b[1] = 0x34;
    let e = decode(&b).unwrap_err();
    assert_eq!(e, DecodeError::BadSync { found: 0x1234 });
    assert!(e.to_string().contains("0x1234"));
}

#[test]
fn bad_crc_reports_expected_and_found() {
    let mut b = heartbeat();
    let good = u16::from_le_bytes([b[20], b[21]]);
    b[21] ^= 0x01;
    let found = u16::from_le_bytes([b[20], b[21]]);
    assert_eq!(
        decode(&b),
        Err(DecodeError::BadCrc {
            expected: good,
            found
        })
    );
}

#[test]
fn unknown_id_is_named_and_its_length_still_known() {
    let b = framed(9999, &[1, 2, 3]);
    assert_eq!(
        decode(&b),
        Err(DecodeError::UnknownMessage { id: 9999, size: 3 })
    );
    assert_eq!(packet_len(&b), Ok(25));
    assert_eq!(decode_header(&b).unwrap().mgid, 9999);
}

#[test]
fn trailing_bytes_after_one_packet_are_rejected() {
    let mut b = heartbeat();
    b.extend_from_slice(&[0, 0, 0]);
    assert_eq!(
        decode(&b),
        Err(DecodeError::TrailingBytes {
            packet_len: 22,
            count: 3
        })
    );
}

#[test]
fn size_field_larger_than_buffer_is_truncated() {
    let mut b = heartbeat();
    b[4] = 10; // claims 10 payload bytes
    assert_eq!(
        decode(&b),
        Err(DecodeError::Truncated {
            needed: 32,
            available: 22
        })
    );
}

#[test]
fn header_size_bigger_than_the_fields_is_a_size_mismatch() {
    // TextMessage with two empty strings uses 4 bytes; declare 6.
    let b = framed(160, &[0, 0, 0, 0, 7, 7]);
    assert_eq!(
        decode(&b),
        Err(DecodeError::SizeMismatch {
            message: "TextMessage",
            declared: 6,
            used: 4
        })
    );
}

#[test]
fn oversized_header_is_rejected() {
    let mut b = heartbeat();
    b[4] = 0xFF;
    b[5] = 0xFF;
    assert_eq!(
        packet_len(&b),
        Err(DecodeError::Oversized { total: 65535 + 22 })
    );
}

#[test]
fn plaintext_length_prefix_beyond_payload_is_named() {
    // TextMessage.origin claims 50 bytes; 2 remain.
    let b = framed(160, &[50, 0, b'a', b'b']);
    let (path, kind) = field_error(decode(&b).unwrap_err());
    assert_eq!(path, "TextMessage.origin");
    assert_eq!(
        kind,
        FieldError::LengthPrefix {
            length: 50,
            remaining: 2
        }
    );
}

#[test]
fn payload_ending_inside_a_number_is_truncated_field() {
    // EstimatedState needs 88 bytes; give 10.
    let b = framed(350, &[0; 10]);
    let (path, kind) = field_error(decode(&b).unwrap_err());
    assert_eq!(path, "EstimatedState.lon");
    assert_eq!(
        kind,
        FieldError::Truncated {
            needed: 8,
            available: 2
        }
    );
}

#[test]
fn message_list_count_beyond_payload_is_named() {
    // MapFeature: id "", feature_type, r, g, b, feature count 1000.
    let b = framed(603, &[0, 0, 0, 1, 2, 3, 0xE8, 0x03, 0, 0]);
    let (path, kind) = field_error(decode(&b).unwrap_err());
    assert_eq!(path, "MapFeature.feature");
    assert_eq!(
        kind,
        FieldError::LengthPrefix {
            length: 1000,
            remaining: 2
        }
    );
}

#[test]
fn unknown_inner_message_names_the_field() {
    // PlanDB REQUEST SET 7 plan "" arg id 4242.
    let b = framed(556, &[0, 0, 7, 0, 0, 0, 0x92, 0x10, 0, 0]);
    let (path, kind) = field_error(decode(&b).unwrap_err());
    assert_eq!(path, "PlanDB.arg");
    assert_eq!(kind, FieldError::UnknownInner { id: 4242 });
}

#[test]
fn wrong_type_in_a_typed_list_names_both_types() {
    // MapFeature.feature holding a Heartbeat (150) instead of a MapPoint.
    let b = framed(603, &[0, 0, 0, 1, 2, 3, 1, 0, 150, 0]);
    let (path, kind) = field_error(decode(&b).unwrap_err());
    assert_eq!(path, "MapFeature.feature[0]");
    assert_eq!(
        kind,
        FieldError::WrongInner {
            expected: "MapPoint",
            found: "Heartbeat"
        }
    );
}

#[test]
fn a_non_maneuver_in_plan_maneuver_data_is_rejected() {
    // PlanManeuver: maneuver_id "", data = Abort (550).
    let b = framed(552, &[0, 0, 0x26, 0x02, 0, 0, 0, 0]);
    let (path, kind) = field_error(decode(&b).unwrap_err());
    assert_eq!(path, "PlanManeuver.data");
    assert!(matches!(
        kind,
        FieldError::WrongInner { found: "Abort", .. }
    ));
}

#[test]
fn nested_error_path_reads_outer_to_inner() {
    // PlanDB.arg = PlanSpecification whose maneuvers[0].data has unknown id 4242.
    let mut p = vec![0, 0, 7, 0, 0, 0]; // type, op, request_id, plan_id ""
    p.extend_from_slice(&551u16.to_le_bytes()); // arg id
    p.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 0, 0, 0]); // plan_id, description, vnamespace, variables, start_man_id
    p.extend_from_slice(&[1, 0]); // one maneuver
    p.extend_from_slice(&552u16.to_le_bytes());
    p.extend_from_slice(&[0, 0]); // maneuver_id ""
    p.extend_from_slice(&4242u16.to_le_bytes());
    let e = decode(&framed(556, &p)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "PlanDB.arg > PlanSpecification.maneuvers[0] > PlanManeuver.data: \
         inner message id 4242 is not a message this codec knows"
    );
}

#[test]
fn invalid_utf8_text_is_rejected() {
    let b = framed(160, &[2, 0, 0xC3, 0x28, 0, 0]);
    let (path, kind) = field_error(decode(&b).unwrap_err());
    assert_eq!(path, "TextMessage.origin");
    assert_eq!(kind, FieldError::InvalidText);
}

#[test]
fn utf8_text_is_accepted_and_reencodes_byte_for_byte() {
    let b = framed(160, &[2, 0, 0xC3, 0xA9, 1, 0, b'x']);
    let packet = decode(&b).unwrap();
    assert_eq!(
        packet.message,
        Message::TextMessage(TextMessage {
            origin: "é".into(),
            text: "x".into()
        })
    );
    assert_eq!(encode(&packet).unwrap(), b);
}

#[test]
fn nesting_beyond_the_limit_is_rejected_not_overflowing_the_stack() {
    // CcuEvent{arg: CcuEvent{arg: ...}} 5000 levels deep: each level is type u8, id "" , arg id.
    let mut p = Vec::new();
    for _ in 0..5000 {
        p.extend_from_slice(&[5, 0, 0]);
        p.extend_from_slice(&606u16.to_le_bytes());
    }
    p.extend_from_slice(&[5, 0, 0, 0xFF, 0xFF]);
    let p = &p[5..]; // the outer CcuEvent's own fields start after its id
    let (_, kind) = field_error(decode(&framed(606, p)).unwrap_err());
    assert_eq!(
        kind,
        FieldError::TooDeep {
            max: MAX_NESTING_DEPTH
        }
    );
}

#[test]
fn encoding_too_deep_nesting_is_an_error() {
    let mut m = Message::Heartbeat(Heartbeat {});
    for _ in 0..=MAX_NESTING_DEPTH {
        m = CcuEvent {
            r#type: CcuEventType::LOG_ENTRY,
            id: String::new(),
            arg: Some(Box::new(m)),
        }
        .into();
    }
    assert!(matches!(
        encode(&Packet {
            header: Header::default(),
            message: m
        }),
        Err(EncodeError::TooDeep { .. })
    ));
}

#[test]
fn rawdata_longer_than_a_u16_prefix_is_an_encode_error_naming_the_field() {
    let ping = SonarData {
        data: vec![0; 70_000],
        ..Default::default()
    };
    let e = encode(&Packet::new(Header::default(), ping)).unwrap_err();
    assert_eq!(
        e,
        EncodeError::FieldTooLong {
            path: "SonarData.data".into(),
            length: 70_000
        }
    );
}

#[test]
fn packet_over_65535_bytes_is_an_encode_error() {
    let ping = SonarData {
        data: vec![0; 65_520],
        ..Default::default()
    };
    assert!(matches!(
        encode(&Packet::new(Header::default(), ping)),
        Err(EncodeError::Oversized { .. })
    ));
    let fits = SonarData {
        data: vec![0; 65_535 - 22 - 18],
        ..Default::default()
    };
    assert_eq!(
        encode(&Packet::new(Header::default(), fits)).unwrap().len(),
        65_535
    );
}

#[test]
fn unknown_enum_values_are_kept() {
    let b = framed(1, &[77, 0, 0, 0]);
    let packet = decode(&b).unwrap();
    let Message::EntityState(state) = &packet.message else {
        panic!("not an EntityState")
    };
    assert_eq!(state.state, HealthState(77));
    assert_eq!(state.state.name(), None);
    assert_eq!(format!("{:?}", state.state), "HealthState(77)");
    assert_eq!(encode(&packet).unwrap(), b);
}

#[test]
fn signalling_nan_survives_bit_for_bit() {
    let snan = f32::from_bits(0x7F80_0001);
    let es = EstimatedState {
        x: snan,
        lat: f64::from_bits(0x7FF0_0000_0000_0001),
        ..Default::default()
    };
    let packet = decode(&encode(&Packet::new(Header::default(), es)).unwrap()).unwrap();
    let Message::EstimatedState(back) = packet.message else {
        panic!("not an EstimatedState")
    };
    assert_eq!(back.x.to_bits(), 0x7F80_0001);
    assert_eq!(back.lat.to_bits(), 0x7FF0_0000_0000_0001);
}

#[test]
fn packets_back_to_back_split_with_offsets_and_skip_unknown_ids() {
    let mut buf = heartbeat();
    buf.extend(framed(9999, &[1, 2, 3]));
    buf.extend(encode(&Packet::new(Header::default(), Abort {})).unwrap());
    buf.extend_from_slice(&[0x54, 0xFE, 0x96]); // a cut-off fourth packet
    let items: Vec<_> = split_packets(&buf).collect();
    assert_eq!(items.len(), 4);
    assert_eq!(items[0].0, 0);
    assert_eq!(
        items[0].1.as_ref().unwrap().message,
        Message::Heartbeat(Heartbeat {})
    );
    assert_eq!(
        items[1],
        (22, Err(DecodeError::UnknownMessage { id: 9999, size: 3 }))
    );
    assert_eq!(items[2].0, 47);
    assert_eq!(
        items[2].1.as_ref().unwrap().message,
        Message::Abort(Abort {})
    );
    assert_eq!(
        items[3],
        (
            69,
            Err(DecodeError::Truncated {
                needed: 20,
                available: 3
            })
        )
    );
}

#[test]
fn decode_prefix_reports_bytes_used() {
    let mut buf = heartbeat();
    buf.extend(heartbeat());
    let (_, used) = decode_prefix(&buf).unwrap();
    assert_eq!(used, 22);
}

#[test]
fn the_deepest_accepted_nesting_encodes_and_decodes_alike() {
    // A PlanSpecification with empty lists at the deepest level is fine both ways.
    let mut m: Message = PlanSpecification::default().into();
    for _ in 0..MAX_NESTING_DEPTH {
        m = CcuEvent {
            r#type: CcuEventType::LOG_ENTRY,
            id: String::new(),
            arg: Some(Box::new(m)),
        }
        .into();
    }
    let packet = Packet {
        header: Header::default(),
        message: m,
    };
    let bytes = encode(&packet).unwrap();
    assert_eq!(decode(&bytes).unwrap(), packet);
}
