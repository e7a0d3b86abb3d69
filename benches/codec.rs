//! Codec hot paths: decoding a typical Measures, encoding a typical Actions and Measures.

use std::hint::black_box;
use std::path::PathBuf;

use ciberrato::protocol::{Actions, decode_measures, encode_actions, encode_measures};
use criterion::{Criterion, criterion_group, criterion_main};

/// The project's test fixtures (`tests/fixtures/README.md`): real datagrams and labs.
fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn codec(c: &mut Criterion) {
    let bytes = std::fs::read(fixtures_dir().join("wire/02-run-rx-measures-t1.bin"))
        .expect("tests/fixtures/wire/02-run-rx-measures-t1.bin");
    let measures = decode_measures(&bytes).expect("a valid Measures");
    let actions = Actions {
        left_motor: Some(0.1234),
        right_motor: Some(-0.05),
        visiting_led: Some(true),
        ..Actions::default()
    };
    let mut out = Vec::with_capacity(1024);

    c.bench_function("decode_measures (02-run-rx-measures-t1)", |b| {
        b.iter(|| decode_measures(black_box(&bytes)))
    });
    c.bench_function("encode_actions", |b| {
        b.iter(|| {
            out.clear();
            encode_actions(black_box(&actions), &mut out);
            out.len()
        })
    });
    c.bench_function("encode_measures (02-run-rx-measures-t1)", |b| {
        b.iter(|| {
            out.clear();
            encode_measures(black_box(&measures), &mut out);
            out.len()
        })
    });
}

criterion_group!(benches, codec);
criterion_main!(benches);
