//! Cross-check against imcpy (Python bindings over DUNE's C++ IMC codec), for every message type:
//! Rust-encoded packets (both byte orders) read by imcpy field for field; imcpy's serialization
//! of the same messages byte-identical to Rust's and decoded back by Rust; plan MD5s equal to
//! md5(imcpy `serialize_fields()`); and LSF logs written by Rust parsed by imcpy packet by packet.
//!
//! The peer is `tests/peer/imcpy_peer.py`, run with `$KELPIE_PYTHON`, else `<workspace>/.venv/bin/python3`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use imc::testgen::Gen;
use imc::*;
use md5::{Digest, Md5};
use serde_json::{json, Value};

/// Generated packets per message type.
const SEEDS_PER_TYPE: u64 = 12;

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("KELPIE_PYTHON") {
        let p = PathBuf::from(p);
        assert!(
            p.exists(),
            "KELPIE_PYTHON={} does not exist: the Python peers are missing",
            p.display()
        );
        return p;
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python3");
    assert!(
        venv.exists(),
        "the Python peers are missing: set KELPIE_PYTHON to a Python with imcpy, or create {} \
         (see imc/README.md, 'Tests': pip install imcpy, then run the test command given there)",
        venv.display()
    );
    venv
}

fn peer(args: &[&str], input: Option<&Value>) -> Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peer/imcpy_peer.py");
    let mut child = Command::new(python())
        .arg(&script)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the imcpy peer");
    {
        let mut stdin = child.stdin.take().expect("peer stdin");
        if let Some(v) = input {
            stdin
                .write_all(v.to_string().as_bytes())
                .expect("write to the imcpy peer");
        }
    }
    let out = child.wait_with_output().expect("run the imcpy peer");
    assert!(
        out.status.success(),
        "imcpy peer failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("peer output is JSON")
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

/// Rust's typed description of a message, for the peer to rebuild it with imcpy.
fn describe(view: &MessageView) -> Value {
    let fields: Vec<Value> = view
        .fields
        .iter()
        .map(|(name, v)| {
            let tv = match v {
                FieldValue::U8(x) => json!({ "u8": x }),
                FieldValue::U16(x) => json!({ "u16": x }),
                FieldValue::U32(x) => json!({ "u32": x }),
                FieldValue::I32(x) => json!({ "i32": x }),
                FieldValue::F32(x) => json!({ "f32": hex(&x.to_bits().to_be_bytes()) }),
                FieldValue::F64(x) => json!({ "f64": hex(&x.to_bits().to_be_bytes()) }),
                FieldValue::Text(s) => json!({ "text": s }),
                FieldValue::Raw(b) => json!({ "raw": hex(b) }),
                FieldValue::Message(m) => json!({ "msg": m.as_ref().map(describe) }),
                FieldValue::List(l) => {
                    json!({ "list": l.iter().map(describe).collect::<Vec<_>>() })
                }
            };
            json!([name, tv])
        })
        .collect();
    json!({ "name": view.name, "id": view.id, "fields": fields })
}

fn describe_header(h: &Header) -> Value {
    json!({
        "timestamp": hex(&h.timestamp.to_bits().to_be_bytes()),
        "src": h.src, "src_ent": h.src_ent, "dst": h.dst, "dst_ent": h.dst_ent,
    })
}

fn float_matches(expected: f64, dumped: &Value) -> bool {
    let Some(h) = dumped.get("float").and_then(Value::as_str) else {
        return false;
    };
    let bits = u64::from_str_radix(h, 16).unwrap_or(0);
    let got = f64::from_bits(bits);
    if expected.is_nan() {
        got.is_nan()
    } else {
        expected.to_bits() == bits
    }
}

/// How imcpy hands a plaintext field to Python: ASCII bytes as they are, every other byte as
/// U+FFFD (its bindings read plaintext as ASCII; DUNE itself keeps the bytes, and imcpy writes str
/// as UTF-8, which the byte-for-byte comparison of its serialization checks).
fn imcpy_text(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii() {
                char::from(b)
            } else {
                char::REPLACEMENT_CHARACTER
            }
        })
        .collect()
}

/// Compares imcpy's dump of a message with Rust's view of it; pushes one line per difference.
fn compare(view: &MessageView, dump: &Value, path: &str, diffs: &mut Vec<String>) {
    if dump.get("id").and_then(Value::as_u64) != Some(u64::from(view.id)) {
        diffs.push(format!(
            "{path}: imcpy read {:?}, Rust sent {}",
            dump.get("name"),
            view.name
        ));
        return;
    }
    let Some(fields) = dump.get("fields").and_then(Value::as_object) else {
        diffs.push(format!("{path}: no fields in imcpy's dump"));
        return;
    };
    let rust_names: Vec<&str> = view.fields.iter().map(|(n, _)| *n).collect();
    let mut py_names: Vec<&str> = fields.keys().map(String::as_str).collect();
    py_names.sort_unstable();
    let mut sorted = rust_names.clone();
    sorted.sort_unstable();
    if sorted != py_names {
        diffs.push(format!(
            "{path}: field names differ: Rust {rust_names:?}, imcpy {py_names:?}"
        ));
        return;
    }
    for (name, v) in &view.fields {
        let d = &fields[*name];
        let here = format!("{path}.{name}");
        let ok = match v {
            FieldValue::U8(x) => d.as_u64() == Some(u64::from(*x)),
            FieldValue::U16(x) => d.as_u64() == Some(u64::from(*x)),
            FieldValue::U32(x) => d.as_u64() == Some(u64::from(*x)),
            FieldValue::I32(x) => d.as_i64() == Some(i64::from(*x)),
            FieldValue::F32(x) => float_matches(f64::from(*x), d),
            FieldValue::F64(x) => float_matches(*x, d),
            FieldValue::Text(s) => d.as_str() == Some(imcpy_text(s).as_str()),
            FieldValue::Raw(b) => d.get("raw").and_then(Value::as_str) == Some(hex(b).as_str()),
            FieldValue::Message(None) => d.is_null(),
            FieldValue::Message(Some(m)) => {
                compare(m, d, &here, diffs);
                true
            }
            FieldValue::List(items) => match d.as_array() {
                Some(arr) if arr.len() == items.len() => {
                    for (i, (m, dm)) in items.iter().zip(arr).enumerate() {
                        compare(m, dm, &format!("{here}[{i}]"), diffs);
                    }
                    true
                }
                _ => false,
            },
        };
        if !ok {
            diffs.push(format!("{here}: Rust {v:?}, imcpy {d}"));
        }
    }
}

fn compare_read(packet: &Packet, read: &Value, what: &str, diffs: &mut Vec<String>) {
    if let Some(e) = read.get("error") {
        diffs.push(format!("{what}: imcpy could not read it: {e}"));
        return;
    }
    let h = &read["header"];
    let ts_ok = float_matches(packet.header.timestamp, &json!({ "float": h["timestamp"] }));
    let addr_ok = h["src"] == packet.header.src
        && h["src_ent"] == packet.header.src_ent
        && h["dst"] == packet.header.dst
        && h["dst_ent"] == packet.header.dst_ent;
    if !ts_ok || !addr_ok {
        diffs.push(format!(
            "{what}: header differs: Rust {:?}, imcpy {h}",
            packet.header
        ));
    }
    compare(&packet.message.view(), &read["msg"], what, diffs);
}

fn fail_on(diffs: Vec<String>) {
    assert!(
        diffs.is_empty(),
        "{} differences, first ones:\n{}",
        diffs.len(),
        diffs[..diffs.len().min(25)].join("\n")
    );
}

#[test]
fn every_message_type_agrees_with_imcpy_in_both_directions() {
    let mut packets = Vec::new();
    for seed in 0..SEEDS_PER_TYPE {
        let mut g = Gen::new(1000 + seed);
        for &id in Message::KNOWN_IDS {
            packets.push(g.packet_of(id).unwrap());
        }
    }
    let cases: Vec<Value> = packets
        .iter()
        .map(|p| {
            json!({
                "le": hex(&encode(p).unwrap()),
                "be": hex(&encode_with_order(p, ByteOrder::Big).unwrap()),
                "header": describe_header(&p.header),
                "msg": describe(&p.message.view()),
            })
        })
        .collect();
    let results = peer(&["packets"], Some(&json!({ "cases": cases })));
    let results = results.as_array().expect("one result per case");
    assert_eq!(results.len(), packets.len());

    let mut diffs = Vec::new();
    let mut plans_checked = 0;
    for (i, (p, r)) in packets.iter().zip(results).enumerate() {
        let what = format!("case {i} ({})", p.message.name());
        // Rust -> imcpy, little- and big-endian.
        compare_read(p, &r["le"], &format!("{what} LE"), &mut diffs);
        compare_read(p, &r["be"], &format!("{what} BE"), &mut diffs);
        // imcpy -> Rust: imcpy's own serialization of the same message.
        let Some(built) = r.get("built").and_then(Value::as_str) else {
            diffs.push(format!(
                "{what}: imcpy could not build it: {}",
                r["build_error"]
            ));
            continue;
        };
        let built = unhex(built);
        let ours = encode(p).unwrap();
        if built != ours {
            diffs.push(format!(
                "{what}: imcpy bytes {} != Rust bytes {}",
                hex(&built),
                hex(&ours)
            ));
        }
        match decode(&built) {
            Ok(back) if format!("{back:?}") == format!("{p:?}") => {}
            Ok(back) => diffs.push(format!("{what}: Rust decoded imcpy's bytes as {back:?}")),
            Err(e) => diffs.push(format!("{what}: Rust cannot decode imcpy's bytes: {e}")),
        }
        // Payload-only bytes and their MD5.
        let payload = payload_bytes(&p.message).unwrap();
        let md5 = hex(&Md5::digest(&payload));
        if r["fields_md5"] != md5.as_str() || r["fields_len"] != payload.len() {
            diffs.push(format!(
                "{what}: serialize_fields md5/len {} {} != Rust {md5} {}",
                r["fields_md5"],
                r["fields_len"],
                payload.len()
            ));
        }
        if let Message::PlanSpecification(spec) = &p.message {
            if r["fields_md5"] != hex(&plan_md5(spec).unwrap()).as_str() {
                diffs.push(format!(
                    "{what}: plan_md5 differs from md5(imcpy serialize_fields())"
                ));
            }
            plans_checked += 1;
        }
    }
    fail_on(diffs);
    assert_eq!(plans_checked, SEEDS_PER_TYPE);
}

#[test]
fn plan_database_md5_matches_imcpy() {
    let mut g = Gen::new(77);
    let specs: Vec<PlanSpecification> = (0..6)
        .map(|i| {
            let Some(Message::PlanSpecification(mut spec)) = g.message_of(PlanSpecification::ID)
            else {
                unreachable!("the generator makes the type asked for")
            };
            // Unique ids, in an order that is not the sorted one.
            spec.plan_id = format!("plan-{}", (i * 7) % 6);
            spec
        })
        .collect();
    let descs: Vec<Value> = specs
        .iter()
        .map(|s| describe(&Message::PlanSpecification(s.clone()).view()))
        .collect();
    let py = peer(&["plandb"], Some(&json!({ "plans": descs })));

    let infos: Vec<PlanDBInformation> = specs
        .iter()
        .map(|s| plan_info(s, 1.0, 0x2001, "kelpie").unwrap())
        .collect();
    let state = plan_db_state(&infos, 2.0, 0x2001, "kelpie");
    assert_eq!(py["db_md5"], hex(&state.md5).as_str());
    assert_eq!(state.plan_count, 6);
    for (info, p) in state.plans_info.iter().zip(py["plans"].as_array().unwrap()) {
        assert_eq!(p["plan_id"], info.plan_id.as_str());
        assert_eq!(p["md5"], hex(&info.md5).as_str());
        assert_eq!(p["size"], info.plan_size);
    }
    assert_eq!(
        state.plan_size,
        infos.iter().map(|i| u32::from(i.plan_size)).sum::<u32>()
    );
}

fn lsf_dir() -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("imc-lsf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn log_packets() -> Vec<Packet> {
    let mut g = Gen::new(4242);
    let mut packets = Vec::new();
    for round in 0..3 {
        for &id in Message::KNOWN_IDS {
            let mut p = g.packet_of(id).unwrap();
            p.header.timestamp = 1_700_000_000.0 + f64::from(round);
            packets.push(p);
        }
    }
    packets
}

fn check_imcpy_reads_log(path: &Path, packets: &[Packet]) {
    let read = peer(&["lsf", path.to_str().unwrap()], None);
    let read = read.as_array().unwrap();
    assert_eq!(
        read.len(),
        packets.len() + 1,
        "imcpy sees every record plus LoggingControl"
    );
    let mut diffs = Vec::new();
    assert_eq!(read[0]["msg"]["name"], "LoggingControl");
    assert_eq!(
        read[0]["msg"]["fields"]["op"], 1,
        "the log starts with LoggingControl STARTED"
    );
    for (i, (p, r)) in packets.iter().zip(&read[1..]).enumerate() {
        compare_read(
            p,
            r,
            &format!("record {} ({})", i + 1, p.message.name()),
            &mut diffs,
        );
    }
    fail_on(diffs);
}

#[test]
fn lsf_written_by_rust_is_read_by_imcpy_packet_by_packet() {
    let dir = lsf_dir();
    let packets = log_packets();
    let start = Header {
        timestamp: 1_700_000_000.0,
        src: 0x2001,
        src_ent: 0,
        dst: ADDRESS_NULL,
        dst_ent: ENTITY_UNKNOWN,
    };

    let plain = dir.join("Data.lsf");
    let mut w = LsfWriter::start(
        std::fs::File::create(&plain).unwrap(),
        start,
        "20231114/221320",
    )
    .unwrap();
    for p in &packets {
        w.write(p).unwrap();
    }
    w.into_inner().unwrap();
    check_imcpy_reads_log(&plain, &packets);

    let gz = dir.join("Data.lsf.gz");
    let mut w = LsfWriter::start_gz(
        std::fs::File::create(&gz).unwrap(),
        start,
        "20231114/221320",
    )
    .unwrap();
    for p in &packets {
        w.write(p).unwrap();
    }
    w.finish_gz().unwrap();
    check_imcpy_reads_log(&gz, &packets);
    std::fs::remove_dir_all(&dir).ok();
}
