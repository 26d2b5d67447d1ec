//! The fuzz harness (stable toolchain, proptest): the scenario parser and checker, the Bottle
//! parsers (text and binary) and the memory loader never panic, never overflow the stack and
//! answer in bounded time, whatever they are given. Every input that ever broke one is kept in
//! `tests/fuzz/<target>/` and replayed by `the_corpus_replays_cleanly`. The case counts keep the
//! whole file to a few seconds on two cores, so `cargo test --all-targets` (and `.ci/run`)
//! runs it on every submission.

use std::path::Path;
use std::time::{Duration, Instant};

use dps::experiment::memory_file;
use dps::yarp::{Bottle, Value};
use proptest::prelude::*;

/// The longest any one input may take (far above what each takes; a quadratic path or a
/// hang is what this catches).
const BUDGET: Duration = Duration::from_secs(10);

fn scenario(text: &str) {
    if let Err(d) = dps::model::load_str("fuzz.dps", text) {
        assert!(!d.is_empty());
        for p in d.problems.iter().take(5) {
            let _ = dps::cli::render(p, dps::cli::ErrorFormat::Plain, false, 80);
            let _ = dps::cli::render(p, dps::cli::ErrorFormat::Json, false, 80);
        }
    }
}

fn bottle_text(text: &str) {
    if let Ok(b) = Bottle::parse(text) {
        // what parses prints back to text that parses to the same shape
        let again = Bottle::parse(&b.to_string());
        assert!(again.is_ok(), "`{b}` does not parse back: {again:?}");
        let bytes = b.to_bytes();
        let _ = Bottle::from_bytes(&bytes);
    }
}

fn bottle_bytes(bytes: &[u8]) {
    let _ = Bottle::from_bytes(bytes);
}

fn memory(text: &str) {
    if let Ok(m) = memory_file::parse(text) {
        let _ = memory_file::validate(&m.memory, &dps::body::BodySpec::default());
    }
}

fn timed(what: &str, f: impl FnOnce()) {
    let start = Instant::now();
    f();
    assert!(
        start.elapsed() < BUDGET,
        "{what} took {:?}",
        start.elapsed()
    );
}

/// A memory written by dps, the seed of the memory mutations.
fn seed_memory() -> String {
    std::fs::read_to_string(corpus().join("memory").join("seed.json")).unwrap_or_default()
}

fn corpus() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fuzz")
}

const SCENARIO: &str = include_str!("../scenarios/experiment-2-icub.dps");

#[test]
fn the_corpus_replays_cleanly() {
    let mut n = 0;
    for (target, run) in [
        (
            "scenario",
            &(|b: &[u8]| scenario(&String::from_utf8_lossy(b))) as &dyn Fn(&[u8]),
        ),
        ("bottle", &|b: &[u8]| {
            bottle_text(&String::from_utf8_lossy(b))
        }),
        ("bottle-bin", &|b: &[u8]| bottle_bytes(b)),
        ("memory", &|b: &[u8]| memory(&String::from_utf8_lossy(b))),
    ] {
        let dir = corpus().join(target);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let bytes = std::fs::read(e.path()).unwrap_or_default();
            let what = e.path().display().to_string();
            // a `.repeat` file stands for an input too big to keep (see `expand`)
            let bytes = if what.ends_with(".repeat") {
                expand(&bytes)
            } else {
                bytes
            };
            timed(&what, || run(&bytes));
            n += 1;
        }
    }
    assert!(n >= 10, "the corpus has only {n} inputs");
}

/// A `.repeat` file, JSON `{"n": N, "prefix": A, "open": B, "middle": C, "close": D,
/// "suffix": E}`, stands for A + B×N + C + D×N + E (a 10^5-deep input in one line).
fn expand(spec: &[u8]) -> Vec<u8> {
    let v: serde_json::Value = serde_json::from_slice(spec).unwrap_or_default();
    let part = |k: &str| v[k].as_str().unwrap_or("").to_string();
    let n = v["n"].as_u64().unwrap_or(0) as usize;
    format!(
        "{}{}{}{}{}",
        part("prefix"),
        part("open").repeat(n),
        part("middle"),
        part("close").repeat(n),
        part("suffix")
    )
    .into_bytes()
}

fn arb_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        any::<i32>().prop_map(Value::Int),
        any::<i64>().prop_map(Value::Int64),
        (-1e9f64..1e9).prop_map(Value::Float),
        "[a-z_]{1,8}".prop_map(|w| Value::vocab(&w)),
        "\\PC{0,12}".prop_map(Value::Str),
        prop::collection::vec(any::<u8>(), 0..8).prop_map(Value::Blob),
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        prop::collection::vec(inner, 0..6).prop_map(Value::List)
    })
}

const BOTTLE_TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    "\"",
    "\\",
    ",",
    " ",
    "\n",
    "\r",
    "ack",
    "-1",
    "1.5e3",
    "inf",
    "nan",
    "0x10",
    "true",
    "\u{0}",
    "é",
    "\u{202e}",
    "observation",
    "name",
    "Self_flag",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    #[test]
    fn bottle_text_never_panics(toks in prop::collection::vec(0..BOTTLE_TOKENS.len(), 0..80)) {
        let text: String = toks.iter().map(|i| BOTTLE_TOKENS[*i]).collect();
        timed(&text, || bottle_text(&text));
    }

    #[test]
    fn bottle_text_of_any_string_never_panics(s in "\\PC{0,200}") {
        bottle_text(&s);
    }

    #[test]
    fn bottles_round_trip_through_text_and_bytes(items in prop::collection::vec(arb_value(), 0..6)) {
        let b = Bottle::new(items);
        let (back, used) = Bottle::from_bytes(&b.to_bytes()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(used, b.to_bytes().len());
        prop_assert_eq!(back.to_string(), b.to_string());
        prop_assert!(Bottle::parse(&b.to_string()).is_ok(), "{}", b);
    }

    #[test]
    fn mutated_binary_bottles_never_panic(
        items in prop::collection::vec(arb_value(), 0..4),
        at in any::<prop::sample::Index>(),
        byte in any::<u8>(),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut bytes = Bottle::new(items).to_bytes();
        if !bytes.is_empty() {
            let i = at.index(bytes.len());
            bytes[i] = byte;
            let end = cut.index(bytes.len() + 1);
            bytes.truncate(end.max(i));
        }
        bottle_bytes(&bytes);
    }

    #[test]
    fn any_bytes_never_panic_the_binary_parser(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        bottle_bytes(&bytes);
    }

    #[test]
    fn mutated_memories_never_panic(at in any::<prop::sample::Index>(), cut in 0..30usize, with in "\\PC{0,6}") {
        let seed = seed_memory();
        prop_assume!(!seed.is_empty());
        let mut i = at.index(seed.len());
        while !seed.is_char_boundary(i) { i -= 1; }
        let mut end = (i + cut).min(seed.len());
        while !seed.is_char_boundary(end) { end -= 1; }
        let text = format!("{}{}{}", &seed[..i], with, &seed[end..]);
        timed("a mutated memory", || memory(&text));
    }

    #[test]
    fn edited_scenarios_check_in_bounded_time(at in any::<prop::sample::Index>(), cut in 0..60usize, with in "[(){}\\[\\]\"a-z0-9 \n\u{202e}\u{feff}]{0,12}") {
        let mut i = at.index(SCENARIO.len());
        while !SCENARIO.is_char_boundary(i) { i -= 1; }
        let mut end = (i + cut).min(SCENARIO.len());
        while !SCENARIO.is_char_boundary(end) { end -= 1; }
        let text = format!("{}{}{}", &SCENARIO[..i], with, &SCENARIO[end..]);
        timed("an edited scenario", || scenario(&text));
    }
}
