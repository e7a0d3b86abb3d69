//! Fuzzing of every decoder without cargo-fuzz (one stable toolchain): seeded inputs — byte
//! mutations of the real datagrams, labs, grids and parameter files, splices between them, and
//! structure-aware XML built from the protocol's own vocabulary — are fed to every datagram
//! decoder (both directions) and to the Lab, Grid and Parameters decoders. For every input it
//! checks: no panic, a bounded time, and a bounded allocation peak (a counting global allocator
//! tracks the bytes live on the decoding thread).
//!
//! The normal test runs a CI-sized campaign (20 000 inputs). The full campaign is ignored:
//!
//! ```text
//! FUZZ_INPUTS=1000000 cargo test --release --test reliability fuzz:: -- --ignored --nocapture
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ciberrato::protocol::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::support::fixtures::fixtures_dir;

// ---------------------------------------------------------------- counting allocator

/// Counts the bytes live on each thread and the highest count since the last reset.
struct CountingAllocator;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn note_alloc(size: usize) {
    let size = isize::try_from(size).unwrap_or(isize::MAX);
    // `try_with` so that allocations during thread teardown are simply not counted.
    let _ = LIVE.try_with(|live| {
        let now = live.get().saturating_add(size);
        live.set(now);
        let _ = PEAK.try_with(|peak| {
            if now > peak.get() {
                peak.set(now);
            }
        });
    });
}

fn note_free(size: usize) {
    let size = isize::try_from(size).unwrap_or(isize::MAX);
    let _ = LIVE.try_with(|live| live.set(live.get().saturating_sub(size)));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_alloc(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_alloc(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note_free(layout.size());
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_free(layout.size());
        note_alloc(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Bytes allocated on this thread (beyond what was live before) at the worst moment of `f`.
fn allocation_peak<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(before));
    let value = f();
    let peak = PEAK.with(Cell::get);
    (value, usize::try_from(peak - before).unwrap_or(0))
}

// ---------------------------------------------------------------- corpus

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            files_under(&path, out);
        } else if path
            .extension()
            .is_some_and(|e| e == "bin" || e == "xml" || e == "XML")
        {
            out.push(path);
        }
    }
}

/// The real datagrams and files, plus datagrams of every type from our encoder.
fn corpus() -> Vec<Vec<u8>> {
    let fixtures = fixtures_dir();
    let mut paths = Vec::new();
    files_under(&fixtures.join("wire"), &mut paths);
    files_under(&fixtures.join("labs"), &mut paths);
    files_under(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps"),
        &mut paths,
    );
    let mut corpus: Vec<Vec<u8>> = paths.iter().filter_map(|p| std::fs::read(p).ok()).collect();
    assert!(
        corpus.len() >= 30,
        "the wire captures and labs of the fixtures are missing ({} files under {})",
        corpus.len(),
        fixtures.display()
    );
    let mut out = Vec::new();
    encode_parameters(&Parameters::default(), &mut out);
    corpus.push(std::mem::take(&mut out));
    let actions = Actions {
        left_motor: Some(0.1),
        right_motor: Some(-0.15),
        end_led: Some(true),
        returning_led: Some(false),
        visiting_led: Some(true),
        sensor_requests: vec![SensorId::Ir(0), SensorId::Beacon(1), SensorId::Compass],
        say: Some("hello & <you>".into()),
    };
    encode_actions(&actions, &mut out);
    corpus.push(std::mem::take(&mut out));
    for command in [
        ViewCommand::Start,
        ViewCommand::Stop,
        ViewCommand::LabReq,
        ViewCommand::GridReq,
        ViewCommand::RemoveRobot { id: 2 },
    ] {
        encode_view_command(&command, &mut out);
        corpus.push(std::mem::take(&mut out));
    }
    corpus
}

// ---------------------------------------------------------------- generators

const ELEMENTS: &[&str] = &[
    "Robot",
    "IRSensor",
    "Actions",
    "Say",
    "SensorRequests",
    "Reply",
    "Parameters",
    "Measures",
    "Sensors",
    "BeaconSensor",
    "GPS",
    "Leds",
    "Buttons",
    "Message",
    "Score",
    "LineSensor",
    "View",
    "Panel",
    "RobotBeacon",
    "Start",
    "Stop",
    "LabReq",
    "GridReq",
    "Restart",
    "Lab",
    "Wall",
    "Corner",
    "Beacon",
    "Target",
    "Row",
    "Grid",
    "Position",
    "Robots",
    "Unknown",
];

const ATTRIBUTES: &[&str] = &[
    "Name",
    "Id",
    "Angle",
    "Time",
    "Compass",
    "Collision",
    "Ground",
    "Value",
    "Sensor",
    "X",
    "Y",
    "Dir",
    "Height",
    "Width",
    "Radius",
    "Pos",
    "Pattern",
    "Status",
    "LeftMotor",
    "RightMotor",
    "EndLed",
    "ReturningLed",
    "VisitingLed",
    "Start",
    "Stop",
    "From",
    "SimTime",
    "CycleTime",
    "CompassNoise",
    "BeaconSensor",
    "NRequestsPerCycle",
    "KeyTime",
    "ScoreSensor",
    "State",
    "Score",
    "ArrivalTime",
    "VisitedMask",
    "Lab",
    "Grid",
];

const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "0.15",
    "1e308",
    "1e999",
    "-1e999",
    "NaN",
    "inf",
    "-inf",
    "4294967296",
    "18446744073709551616",
    "-2147483649",
    "On",
    "Off",
    "Yes",
    "NotVisible",
    "Ok",
    "Refused",
    "Running",
    "  |  |     |",
    "&amp;&lt;&gt;&quot;&apos;",
    "&#x41;&#65;",
    "&#0;",
    "&#x110000;",
    "&unknown;",
    "&",
    "<",
    "\"",
    "0x10",
    "1.5.5",
    "",
    " 12 ",
    "\u{e9}\u{1F600}",
];

const TOKENS: &[&[u8]] = &[
    b"<",
    b">",
    b"/>",
    b"</",
    b"\"",
    b"'",
    b"=",
    b"&",
    b"&amp;",
    b"&#",
    b"&#x",
    b";",
    b"<!--",
    b"-->",
    b"<![CDATA[",
    b"]]>",
    b"<?xml version=\"1.0\"?>",
    b"<!DOCTYPE x [<!ENTITY a \"b\">]>",
    b"\0",
    b"\r\n",
    b"\xff\xfe",
    b"\xc3",
    b" Id=\"1\"",
    b" X=\"1e999\"",
];

fn pick<'a, T>(rng: &mut ChaCha8Rng, items: &'a [T]) -> &'a T {
    &items[rng.random_range(0..items.len())]
}

fn random_value(rng: &mut ChaCha8Rng) -> String {
    match rng.random_range(0..4) {
        0 => format!("{}", rng.random_range(-1000i64..1000)),
        1 => format!(
            "{:e}",
            rng.random::<f64>() * 10f64.powi(rng.random_range(-40..40))
        ),
        2 => "x".repeat(rng.random_range(0..300)),
        _ => (*pick(rng, VALUES)).to_string(),
    }
}

fn xml_element(rng: &mut ChaCha8Rng, depth: u32, out: &mut String) {
    let name = *pick(rng, ELEMENTS);
    out.push('<');
    out.push_str(name);
    for _ in 0..rng.random_range(0..6) {
        let attribute = *pick(rng, ATTRIBUTES);
        let quote = if rng.random_bool(0.9) { '"' } else { '\'' };
        out.push(' ');
        out.push_str(attribute);
        out.push('=');
        out.push(quote);
        out.push_str(&random_value(rng));
        out.push(quote);
    }
    let children = if depth < 4 { rng.random_range(0..5) } else { 0 };
    if children == 0 && rng.random_bool(0.5) {
        out.push_str("/>");
        return;
    }
    out.push('>');
    for _ in 0..children {
        if rng.random_bool(0.2) {
            out.push_str(&random_value(rng));
        }
        xml_element(rng, depth + 1, out);
    }
    if rng.random_bool(0.97) {
        let other = *pick(rng, ELEMENTS);
        out.push_str("</");
        out.push_str(if rng.random_bool(0.97) { name } else { other });
        out.push('>');
    }
}

/// A structure-aware document: a random tree of protocol elements and attributes.
fn generated_xml(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut text = String::new();
    if rng.random_bool(0.2) {
        text.push_str("<?xml version=\"1.0\"?>\n");
    }
    xml_element(rng, 0, &mut text);
    if rng.random_bool(0.3) {
        text.push('\0');
    }
    text.into_bytes()
}

fn mutate(rng: &mut ChaCha8Rng, corpus: &[Vec<u8>], input: &mut Vec<u8>) {
    for _ in 0..rng.random_range(1..=4) {
        let len = input.len();
        match rng.random_range(0..8) {
            0 if len > 0 => {
                let i = rng.random_range(0..len);
                input[i] ^= 1 << rng.random_range(0..8);
            }
            1 if len > 0 => {
                let i = rng.random_range(0..len);
                input[i] = rng.random();
            }
            2 if len > 0 => {
                let start = rng.random_range(0..len);
                let end = rng.random_range(start..=len.min(start + 64));
                input.drain(start..end);
            }
            3 => {
                let at = rng.random_range(0..=len);
                let token = *pick(rng, TOKENS);
                input.splice(at..at, token.iter().copied());
            }
            4 if len > 0 => {
                // Repeat a chunk (deep nesting, repeated attributes, long lists).
                let start = rng.random_range(0..len);
                let end = rng.random_range(start..=len.min(start + 128));
                let chunk = input[start..end].to_vec();
                for _ in 0..rng.random_range(1..8) {
                    input.splice(start..start, chunk.iter().copied());
                }
            }
            5 => {
                // Splice: the head of this input and the tail of another.
                let other = pick(rng, corpus);
                let cut = rng.random_range(0..=len);
                let from = rng.random_range(0..=other.len());
                input.truncate(cut);
                input.extend_from_slice(&other[from..]);
            }
            6 if len > 0 => {
                input.truncate(rng.random_range(0..len));
            }
            _ => {
                // Overwrite a run of digits inside a value.
                let value = random_value(rng);
                let at = rng.random_range(0..=len);
                input.splice(at..at, value.bytes());
            }
        }
    }
}

fn next_input(rng: &mut ChaCha8Rng, corpus: &[Vec<u8>]) -> Vec<u8> {
    match rng.random_range(0..10) {
        0..=5 => {
            let mut input = pick(rng, corpus).clone();
            mutate(rng, corpus, &mut input);
            input
        }
        6..=8 => {
            let mut input = generated_xml(rng);
            if rng.random_bool(0.3) {
                mutate(rng, corpus, &mut input);
            }
            input
        }
        _ => {
            let len = rng.random_range(0..256);
            (0..len).map(|_| rng.random()).collect()
        }
    }
}

// ---------------------------------------------------------------- the campaign

/// Every decoder on one input; the results are thrown away (only panics, time and memory count),
/// but a datagram that decodes is re-encoded and decoded again.
fn decode_everything(input: &[u8]) -> usize {
    let mut decoded = 0;
    let mut out = Vec::new();
    if let Ok(message) = decode_sim(input) {
        decoded += 1;
        encode_sim(&message, &mut out);
        let _ = decode_sim(&out);
    }
    if let Ok(message) = decode_client(input) {
        decoded += 1;
        out.clear();
        encode_client(&message, &mut out);
        let _ = decode_client(&out);
    }
    decoded += usize::from(decode_reply(input).is_ok());
    decoded += usize::from(decode_measures(input).is_ok());
    decoded += usize::from(decode_view_robot(input).is_ok());
    decoded += usize::from(decode_registration(input).is_ok());
    decoded += usize::from(decode_actions(input).is_ok());
    decoded += usize::from(decode_view_command(input).is_ok());
    let text = String::from_utf8_lossy(input);
    if let Ok(lab) = decode_lab(&text) {
        decoded += 1;
        out.clear();
        encode_lab(&lab, &mut out);
        let _ = decode_lab(&String::from_utf8_lossy(&out));
    }
    decoded += usize::from(decode_grid(&text).is_ok());
    let mut params = Parameters::default();
    decoded += usize::from(apply_parameters(&text, &mut params).is_ok());
    decoded
}

struct Campaign {
    inputs: u64,
    decoded: u64,
    slowest: Duration,
    largest_peak: usize,
    longest_input: usize,
}

/// The allocation a decoder may need for an input of `len` bytes: the decoded structure of a
/// lab is several times its text (walls as f64 pairs), never more than this.
fn allocation_bound(len: usize) -> usize {
    (1 << 20) + 64 * len
}

fn run_campaign(seed: u64, inputs: u64, max_time: Duration) -> Campaign {
    let corpus = corpus();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut campaign = Campaign {
        inputs: 0,
        decoded: 0,
        slowest: Duration::ZERO,
        largest_peak: 0,
        longest_input: 0,
    };
    for n in 0..inputs {
        let input = next_input(&mut rng, &corpus);
        let started = Instant::now();
        let outcome = std::panic::catch_unwind(|| allocation_peak(|| decode_everything(&input)));
        let elapsed = started.elapsed();
        let Ok((decoded, peak)) = outcome else {
            let dump = std::env::temp_dir().join(format!("ciberrato-fuzz-{seed}-{n}.bin"));
            let _ = std::fs::write(&dump, &input);
            panic!(
                "input {n} (seed {seed}) made a decoder panic; saved to {}",
                dump.display()
            );
        };
        assert!(
            elapsed <= max_time,
            "input {n} (seed {seed}, {} bytes) took {elapsed:?}",
            input.len()
        );
        assert!(
            peak <= allocation_bound(input.len()),
            "input {n} (seed {seed}, {} bytes) allocated {peak} bytes at its peak",
            input.len()
        );
        campaign.inputs += 1;
        campaign.decoded += decoded as u64;
        campaign.slowest = campaign.slowest.max(elapsed);
        campaign.largest_peak = campaign.largest_peak.max(peak);
        campaign.longest_input = campaign.longest_input.max(input.len());
    }
    campaign
}

fn report(name: &str, c: &Campaign) {
    println!(
        "{name}: {} inputs, {} successful decodes, slowest input {:?}, largest allocation peak {} \
         bytes, longest input {} bytes",
        c.inputs, c.decoded, c.slowest, c.largest_peak, c.longest_input
    );
}

#[test]
fn the_allocation_counter_sees_a_vector() {
    let (_, peak) = allocation_peak(|| vec![0u8; 100_000]);
    assert!((100_000..200_000).contains(&peak), "peak {peak}");
}

#[test]
fn an_oversized_datagram_is_refused_without_a_large_allocation() {
    let mut big = b"<Actions LeftMotor=\"0.1\">".to_vec();
    big.extend(std::iter::repeat_n(b' ', 1 << 20));
    big.extend_from_slice(b"</Actions>");
    let (result, peak) = allocation_peak(|| decode_actions(&big));
    assert!(
        matches!(result, Err(DecodeError::TooLarge { .. })),
        "{result:?}"
    );
    assert!(peak < 4096, "peak {peak}");
}

#[test]
fn fuzz_ci_sized() {
    let campaign = run_campaign(0x5eed_0001, 20_000, Duration::from_secs(5));
    report("fuzz_ci_sized", &campaign);
    assert_eq!(campaign.inputs, 20_000);
    // The generator is useful only if some inputs get through the decoders.
    assert!(campaign.decoded > 500, "only {} decodes", campaign.decoded);
}

/// The full campaign: `FUZZ_INPUTS` inputs (default one million), `FUZZ_SEED` (default 1).
#[test]
#[ignore = "long: run in release with --ignored"]
fn fuzz_full() {
    let inputs = std::env::var("FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let seed = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let campaign = run_campaign(seed, inputs, Duration::from_secs(2));
    report("fuzz_full", &campaign);
    assert_eq!(campaign.inputs, inputs);
}
