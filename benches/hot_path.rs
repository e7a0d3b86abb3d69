//! A robot's hot path per cycle, as its task runs it between the receive and the send: decode
//! the Measures datagram, fold it into the sensor cache, decide, encode the Actions. Over the
//! 300 Measures datagrams one agent-driven robot receives on the Ciber2005 final lab (encoded
//! as the embedded simulator sends them), with the real agent and with fixed zero motors (the
//! stress tool's trivial robot: decode and encode only).

#[path = "support/recorded.rs"]
mod recorded;

use std::hint::black_box;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::{Actions, SimMessage, decode_sim, encode_actions, encode_measures};
use ciberrato::sensors::SensorCache;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const CYCLES: usize = 300;

fn hot_path(c: &mut Criterion) {
    let (params, measures) = recorded::measures(CYCLES);
    let datagrams: Vec<Vec<u8>> = measures
        .iter()
        .map(|m| {
            let mut bytes = Vec::new();
            encode_measures(m, &mut bytes);
            bytes
        })
        .collect();
    let zero = Actions {
        left_motor: Some(0.0),
        right_motor: Some(0.0),
        ..Actions::default()
    };
    let mut out = Vec::with_capacity(256);
    let mut group = c.benchmark_group("hot_path");
    group.throughput(Throughput::Elements(datagrams.len() as u64));
    group.bench_function("decode, decide, encode: 300 cycles, Ciber2005 final", |b| {
        b.iter(|| {
            let mut agent = Agent::new(AgentConfig::default(), &params);
            let mut cache = SensorCache::new();
            for bytes in &datagrams {
                if let Ok(SimMessage::Measures(m)) = decode_sim(black_box(bytes)) {
                    let freshness = cache.update(&m);
                    out.clear();
                    encode_actions(&agent.decide(&cache, freshness), &mut out);
                }
            }
            out.len()
        })
    });
    group.bench_function("decode, fixed answer, encode: 300 cycles", |b| {
        b.iter(|| {
            for bytes in &datagrams {
                if let Ok(SimMessage::Measures(m)) = decode_sim(black_box(bytes)) {
                    out.clear();
                    encode_actions(black_box(&zero), &mut out);
                    black_box(m.time);
                }
            }
            out.len()
        })
    });
    group.finish();
}

criterion_group!(benches, hot_path);
criterion_main!(benches);
