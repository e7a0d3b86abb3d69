//! Codec hot paths: decoding a typical Measures, encoding a typical Actions and Measures.

use std::hint::black_box;
use std::path::PathBuf;

use ciberrato::protocol::{Actions, decode_measures, encode_actions, encode_measures};
use criterion::{Criterion, criterion_group, criterion_main};

fn shared_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("CIBERRATO_SHARED") {
        return PathBuf::from(dir);
    }
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared");
    if beside.is_dir() {
        return beside;
    }
    PathBuf::from("/work/shared")
}

fn codec(c: &mut Criterion) {
    let bytes = std::fs::read(shared_dir().join("wire/02-run-rx-measures-t1.bin"))
        .expect("the shared wire directory is needed for this benchmark");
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
