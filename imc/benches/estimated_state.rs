//! Encode and decode of one EstimatedState packet (110 bytes), the message a bridge sends most.
//! Run: `cargo bench -p imc --bench estimated_state`.

use criterion::{criterion_group, criterion_main, Criterion};
use imc::{decode, encode, EstimatedState, Header, Packet};
use std::hint::black_box;

fn estimated_state() -> Packet {
    let es = EstimatedState {
        lat: 1.0364,
        lon: 0.2103,
        height: 0.0,
        depth: 2.0,
        alt: 12.5,
        psi: 1.2,
        u: 1.1,
        vx: 0.9,
        vy: 0.3,
        ..Default::default()
    };
    Packet::new(
        Header {
            timestamp: 1_700_000_000.25,
            src: 0x2001,
            src_ent: 0,
            dst: 0x4001,
            dst_ent: 0xFF,
        },
        es,
    )
}

fn bench(c: &mut Criterion) {
    let packet = estimated_state();
    let bytes = encode(&packet).unwrap();
    assert_eq!(bytes.len(), 110);
    c.bench_function("encode EstimatedState", |b| {
        b.iter(|| encode(black_box(&packet)).unwrap())
    });
    c.bench_function("decode EstimatedState", |b| {
        b.iter(|| decode(black_box(&bytes)).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
