//! Criterion benchmarks of issue 9's targets: step time against objects in the world, rule
//! evaluation, memory load and save against size, time per execution along a long run, and
//! RSS per schema. Each group keeps its own run time short (`sample_size(10)`, small
//! measurement times); `DPS_BENCH_LONG` sets the longest run (default 10^4 executions).

#[path = "support/memories.rs"]
mod memories;

use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

use dps::agent::{Agent, Memory};
use dps::body::{ActionCall, Body};
use dps::experiment::memory_file;
use dps::model::{self, Scenario, StageOp};
use dps::world::World;

/// A grid world with `n` objects (red and blue cubes), all in one cell or spread over the
/// cells, and `rules` extra rules on `grasp` (each matching every object in the hand's cell).
fn objects_scenario(n: usize, side: i64, one_cell: bool, rules: usize) -> Scenario {
    let mut s = format!("dps 1\nuse std::grid\nuse std::senses\ngrid {side} x {side}\n");
    s.push_str("body hand { at: (0, 0) }\n");
    for i in 0..n as i64 {
        let (x, y) = if one_cell {
            (0, 0)
        } else {
            (i % side, (i / side) % side)
        };
        let c = if i % 2 == 0 { "red" } else { "blue" };
        s.push_str(&format!(
            "object o{i} {{ colour: {c}, shape: cube, feel: hard, at: ({x}, {y}) }}\n"
        ));
    }
    for r in 0..rules {
        s.push_str(&format!(
            "rule extra{r}: on grasp when body b, object o at b.at, not o.held, no object p where p.held => set o.touchable = true\n"
        ));
    }
    s.push_str("agent {\n  bootstrap reach(x, y) for cell(x, y) expect proprioception { x: x, y: y }\n  bootstrap grasp\n  bootstrap release\n}\nexperiment {\n  stage play { run 10 }\n}\n");
    let path = std::env::temp_dir().join(format!(
        "dps-bench-{}-{n}-{side}-{one_cell}-{rules}.dps",
        std::process::id()
    ));
    std::fs::write(&path, s).expect("a temporary scenario");
    let sc = model::load(&path).unwrap_or_else(|d| panic!("{d}"));
    let _ = std::fs::remove_file(&path);
    sc
}

/// A noisy world (issue 9): a `side` × `side` grid of `n` `std::icub` objects, colour blobs
/// of random hue, saturation, value and area perceived with the library's sensor noise, at
/// random cells, and a 10 % tolerance; the hand reaches every cell (gaze `5 x`, `5 y`).
fn noisy_scenario(n: usize, side: i64) -> Scenario {
    let mut s = format!("dps 1\nuse std::icub\ngrid {side} x {side}\nbody hand {{ at: (0, 0) }}\n");
    let mut state = 1u64;
    let mut next = |below: u64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) % below
    };
    for i in 0..n {
        let (x, y) = (next(side as u64), next(side as u64));
        let mut blob = |name: &str| format!("{name}: {:.1}", next(1000) as f64 / 10.0);
        let (h, sa, v, a) = (blob("hue"), blob("saturation"), blob("value"), blob("area"));
        s.push_str(&format!(
            "object o{i} {{ colour: red, shape: cube, feel: hard, at: ({x}, {y}), {h}, {sa}, {v}, {a} }}\n"
        ));
    }
    s.push_str("agent {\n  tolerance 10%\n  bootstrap reach(x * 5, y * 5) for cell(x, y) expect proprioceptive { gaze_x: x * 5, gaze_y: y * 5 }\n  bootstrap grasp\n  bootstrap release\n}\nexperiment {\n  stage play { run 10 }\n}\n");
    let path = std::env::temp_dir().join(format!("dps-bench-noisy-{}-{n}.dps", std::process::id()));
    std::fs::write(&path, s).expect("a temporary scenario");
    let sc = model::load(&path).unwrap_or_else(|d| panic!("{d}"));
    let _ = std::fs::remove_file(&path);
    sc
}

fn objects(c: &mut Criterion) {
    let mut group = c.benchmark_group("objects");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(3));
    for (n, one) in [(10, false), (100, false), (1000, false), (1000, true)] {
        let sc = objects_scenario(n, 20, one, 0);
        let mut world = World::new(&sc, 1);
        let mut agent = Agent::new(sc.agent.clone(), world.spec().clone());
        // Warm up: the agent has learned a little before it is timed.
        for _ in 0..5 {
            agent.step(&mut world).expect("step");
        }
        let name = if one { "in one cell" } else { "spread" };
        group.bench_with_input(
            BenchmarkId::new(format!("agent step, {name}"), n),
            &n,
            |b, _| b.iter(|| agent.step(&mut world).expect("step")),
        );
        let mut w = World::new(&sc, 1);
        group.bench_with_input(
            BenchmarkId::new(format!("perceive, {name}"), n),
            &n,
            |b, _| b.iter(|| w.perceive().expect("perceive")),
        );
    }
    // 1,000 noisy objects: every blob is perceived a little differently each step, so the
    // whole-world patterns of what the agent learns match nothing exactly (session 15).
    let sc = noisy_scenario(1000, 20);
    let mut world = World::new(&sc, 1);
    let mut agent = Agent::new(sc.agent.clone(), world.spec().clone());
    for _ in 0..5 {
        agent.step(&mut world).expect("step");
    }
    group.bench_function(BenchmarkId::new("agent step, noisy", 1000), |b| {
        b.iter(|| agent.step(&mut world).expect("step"))
    });
    group.finish();
}

fn rules(c: &mut Criterion) {
    let mut group = c.benchmark_group("rules");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(3));
    for (n, rules) in [(1000, 1), (1000, 100), (100, 100)] {
        let sc = objects_scenario(n, 5, false, rules);
        let mut world = World::new(&sc, 1);
        let grasp = ActionCall::new("grasp", vec![]);
        let release = ActionCall::new("release", vec![]);
        group.bench_with_input(
            BenchmarkId::new(format!("grasp+release, {rules} extra rules"), n),
            &n,
            |b, _| {
                b.iter(|| {
                    world.perform(&grasp).expect("grasp");
                    world.perform(&release).expect("release");
                })
            },
        );
    }
    group.finish();
}

/// Which memory a `memory/…` figure loads: Experiment 2's schemas repeated with the hole
/// fixed (their links grow with the square of the copies) or each copy in its own region.
#[derive(Clone, Copy)]
enum Shape {
    HoleFixed,
    Regions,
}

impl Shape {
    fn name(self) -> &'static str {
        match self {
            Shape::HoleFixed => "hole fixed",
            Shape::Regions => "regions",
        }
    }

    fn memory(self, base: &serde_json::Value, n: usize) -> serde_json::Value {
        match self {
            Shape::HoleFixed => memories::exp2_repeated(base, n),
            Shape::Regions => memories::exp2_regions(base, n),
        }
    }
}

fn memory(c: &mut Criterion) {
    let base = memories::exp2_memory();
    let mut group = c.benchmark_group("memory");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(2));
    // With the hole fixed, 3,000 schemas hold 7 · 10^5 links (each one checked and weighed on
    // load), 10^4 about 8 · 10^6 and 10^5 would hold 8 · 10^8: it stops at 3,000.
    let runs: Vec<(Shape, usize)> = [100usize, 1_000, 3_000]
        .iter()
        .map(|&n| (Shape::HoleFixed, n))
        .chain(
            [100usize, 1_000, 10_000, 100_000]
                .iter()
                .map(|&n| (Shape::Regions, n)),
        )
        .collect();
    let runs = if measuring() { &runs[..] } else { &runs[..1] };
    for &(shape, n) in runs {
        let text = serde_json::to_string(&shape.memory(&base, n)).expect("json");
        // The loaded memory is dropped outside the timing (`iter_with_large_drop`): freeing
        // 10^5 schemas is about a fifth of the time of loading them, and `dps run` frees it
        // at exit, not when it loads.
        group.bench_with_input(
            BenchmarkId::new(format!("load, {}", shape.name()), n),
            &text,
            |b, text| {
                b.iter_with_large_drop(|| serde_json::from_str::<Memory>(text).expect("loads"))
            },
        );
        let m: Memory = serde_json::from_str(&text).expect("loads");
        group.bench_with_input(
            BenchmarkId::new(format!("save, {}", shape.name()), n),
            &m,
            |b, m| b.iter(|| serde_json::to_string(m).expect("saves")),
        );
        // What `--memory-out` and `--memory-in` do: the memory file, fingerprint and all,
        // pretty-printed.
        let file = memory_file::to_json(&m, &no_fingerprint()).expect("saves");
        group.bench_with_input(
            BenchmarkId::new(format!("save file, {}", shape.name()), n),
            &m,
            |b, m| b.iter(|| memory_file::to_json(m, &no_fingerprint()).expect("saves")),
        );
        group.bench_with_input(
            BenchmarkId::new(format!("load file, {}", shape.name()), n),
            &file,
            |b, file| b.iter_with_large_drop(|| memory_file::parse(file).expect("loads")),
        );
    }
    group.finish();
    // RSS per schema, measured in a fresh process (this one's heap is full of freed pages): the
    // bench runs itself on a saved memory file and reports the resident set around the load.
    let rss_runs = [
        (Shape::HoleFixed, 3_000usize),
        (Shape::Regions, 10_000),
        (Shape::Regions, 100_000),
    ];
    for &(shape, n) in sizes(&rss_runs) {
        let path =
            std::env::temp_dir().join(format!("dps-bench-rss-{}-{n}.json", std::process::id()));
        let text = serde_json::to_string(&shape.memory(&base, n)).expect("json");
        std::fs::write(&path, &text).expect("a temporary memory");
        let out = std::env::current_exe()
            .ok()
            .and_then(|exe| {
                std::process::Command::new(exe)
                    .env("DPS_BENCH_RSS_FILE", &path)
                    .output()
                    .ok()
            })
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .unwrap_or_default();
        println!(
            "{}: {out} (JSON {:.0} bytes per schema)",
            shape.name(),
            text.len() as f64 / n as f64
        );
        let _ = std::fs::remove_file(&path);
    }
}

/// A fingerprint of nothing, for timing the memory file's envelope.
fn no_fingerprint() -> memory_file::Fingerprint {
    memory_file::Fingerprint {
        actions: Vec::new(),
        ranges: Vec::new(),
        bootstrap: Vec::new(),
    }
}

/// In the child process of the RSS measurement: load the memory file, report, exit.
fn rss_child() {
    let Ok(path) = std::env::var("DPS_BENCH_RSS_FILE") else {
        return;
    };
    // `DPS_BENCH_WRITE_REGIONS=n`: write the regions memory of `n` schemas there instead, so
    // that two builds can be timed (or profiled) loading the same file.
    if let Some(n) = std::env::var("DPS_BENCH_WRITE_REGIONS")
        .ok()
        .and_then(|n| n.parse().ok())
    {
        let text = serde_json::to_string(&Shape::Regions.memory(&memories::exp2_memory(), n))
            .expect("json");
        std::fs::write(&path, text).expect("the memory file");
        std::process::exit(0);
    }
    let text = std::fs::read_to_string(&path).expect("the memory file");
    let before = rss();
    let t = Instant::now();
    let m: Memory = serde_json::from_str(&text).expect("loads");
    let took = t.elapsed();
    let after = rss();
    drop(m);
    // And as `--memory-in` reads it: the memory file's envelope (version, fingerprint) too.
    let t = Instant::now();
    let m = memory_file::parse(&text).expect("loads").memory;
    let as_file = t.elapsed();
    println!(
        "RSS: {} schemas hold {:.1} MB, {:.0} bytes per schema; loaded in a fresh process in {took:.2?} ({as_file:.2?} as a memory file, after the first load)",
        m.schemas().len(),
        (after - before) as f64 / 1e6,
        (after - before) as f64 / m.schemas().len() as f64
    );
    std::process::exit(0);
}

/// Resident set size in bytes, from /proc/self/statm (0 where there is none).
fn rss() -> i64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: i64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

/// Experiment 2's world played for a long time: the world is reset every 50 executions, so
/// play goes on in the same world. Runs first (it also hosts the RSS child, see `memory`).
fn long_run(c: &mut Criterion) {
    rss_child();
    let longest: u64 = std::env::var("DPS_BENCH_LONG")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if measuring() { 10_000 } else { 1_000 });
    let sc = memories::scenario("experiment-2-sim");
    let mut world = World::new(&sc, 1);
    let mut agent = Agent::new(sc.agent.clone(), world.spec().clone());
    let mut group = c.benchmark_group("long run");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(2));
    let mut done = 0u64;
    let mut mark = 1_000u64;
    let start = Instant::now();
    while mark <= longest {
        let t = Instant::now();
        let from = done;
        while done < mark {
            agent.step(&mut world).expect("step");
            done += 1;
            if done.is_multiple_of(50) {
                world.apply(&StageOp::ResetWorld).expect("reset");
            }
        }
        println!(
            "long run: executions {from}..{mark}: {:.1} µs per execution, RSS {:.1} MB, {} schemas, {} chains",
            t.elapsed().as_secs_f64() * 1e6 / (mark - from) as f64,
            rss() as f64 / 1e6,
            agent.memory().schemas().len(),
            agent.memory().chains().len()
        );
        let (mut a, mut w) = (agent.clone(), world.clone());
        group.bench_function(BenchmarkId::new("step after executions", mark), |b| {
            b.iter(|| a.step(&mut w).expect("step"))
        });
        mark *= 10;
    }
    println!("long run: {done} executions in {:?}", start.elapsed());
    group.finish();
}

// The long run first, so that its RSS figures are not those of the big memories.
/// Whether criterion measures (`cargo bench` passes `--bench`); under `cargo test` each bench
/// runs once as a smoke test, and the largest sizes would only cost CI minutes.
fn measuring() -> bool {
    std::env::args().any(|a| a == "--bench")
}

/// The sizes to run: all when measuring, the smallest one as a smoke test.
fn sizes<T>(all: &[T]) -> &[T] {
    if measuring() { all } else { &all[..1] }
}

criterion_group!(benches, long_run, objects, rules, memory);
criterion_main!(benches);
