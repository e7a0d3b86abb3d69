//! Cost of one agent decision (target ≤ 5 µs): a new cycle with four IR readings, compass,
//! ground, a visible beacon and a heard message, folded into the cache and decided on.

use std::hint::black_box;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::{
    BeaconMeasure, BeaconReading, Buttons, HeardMessage, Leds, Measures, Parameters,
};
use ciberrato::sensors::SensorCache;
use criterion::{Criterion, criterion_group, criterion_main};

fn measures(time: u32) -> Measures {
    // A wall slowly approaching on the left and a beacon swinging around.
    let phase = f64::from(time % 200) / 200.0;
    Measures {
        time,
        collision: Some(false),
        compass: Some((phase * 360.0 - 180.0).round()),
        ground: Some(-1),
        ir: [Some(0.4), Some(0.8 + phase), Some(0.2), Some(0.1)],
        beacons: vec![BeaconMeasure {
            id: 0,
            reading: BeaconReading::Visible((phase * 120.0 - 60.0).round()),
        }],
        messages: vec![HeardMessage {
            from: 2,
            text: "hello".into(),
        }],
        leds: Some(Leds::default()),
        buttons: Some(Buttons {
            start: true,
            stop: false,
        }),
        ..Measures::default()
    }
}

fn decision(c: &mut Criterion) {
    let params = Parameters {
        beacon_sensor: true,
        ..Parameters::default()
    };
    let script: Vec<Measures> = (0..1000).map(measures).collect();
    c.bench_function("decide (new cycle)", |b| {
        let mut agent = Agent::new(AgentConfig::default(), &params);
        let mut cache = SensorCache::new();
        let mut time = 0u32;
        b.iter(|| {
            time += 1;
            let mut m = script[time as usize % script.len()].clone();
            m.time = time;
            let freshness = cache.update(&m);
            black_box(agent.decide(black_box(&cache), freshness))
        });
    });
}

criterion_group!(benches, decision);
criterion_main!(benches);
