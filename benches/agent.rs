//! Criterion benchmarks of the agent: one selection step (perceive, select, execute, learn)
//! with 100,000 schemas in memory, and a long run from a fresh memory.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use serde_json::{Value as J, json};

use dps::agent::config::AgentConfig;
use dps::agent::{Agent, Memory};
use dps::body::Body;

const W: i64 = 50;
const KINDS: [(&str, &str, &str); 4] = [
    ("red", "cube", "hard"),
    ("blue", "cube", "hard"),
    ("red", "ball", "soft"),
    ("green", "ball", "soft"),
];

/// A small deterministic generator (xorshift), so the memory is the same every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: i64) -> i64 {
        (self.next() % n as u64) as i64
    }
}

fn vis(k: usize, x: i64, y: i64) -> J {
    json!({"sensor": "visual", "body": false, "props": {"colour": KINDS[k].0, "shape": KINDS[k].1, "x": x, "y": y}})
}
fn touch(k: usize, holding: bool) -> J {
    json!({"sensor": "touch", "body": false, "props": {"feel": KINDS[k].2, "holding": holding}})
}
fn hand(x: i64, y: i64, grip: f64) -> J {
    json!({"sensor": "proprioception", "body": true, "props": {"x": x, "y": y, "grip": grip}})
}
fn grip(g: f64) -> J {
    json!({"sensor": "proprioception", "body": true, "props": {"grip": g}})
}

/// `n` learned schemas of the four kinds the grid world produces (reach an object, grasp it,
/// carry it, release it), at random objects and cells of a 50 x 50 grid, as a saved memory.
fn memory(n: usize, boot: &AgentConfig) -> Memory {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut schemas = Vec::with_capacity(n + boot.bootstrap.len());
    for b in &boot.bootstrap {
        let post: Vec<J> = b
            .post
            .iter()
            .map(|o| serde_json::to_value(o).unwrap())
            .collect();
        schemas.push(json!({"action": b.action, "pre": [], "post": post, "bootstrap": true}));
    }
    for _ in 0..n {
        let k = rng.below(4) as usize;
        let (x, y, tx, ty) = (rng.below(W), rng.below(W), rng.below(W), rng.below(W));
        let (action, pre, post, focus) = match rng.below(4) {
            0 => (
                json!({"name": "reach", "args": [tx, ty]}),
                json!([vis(k, tx, ty), grip(0.0)]),
                json!([vis(k, tx, ty), touch(k, false), hand(tx, ty, 0.0)]),
                json!([vis(k, tx, ty), touch(k, false)]),
            ),
            1 => (
                json!({"name": "grasp", "args": []}),
                json!([vis(k, x, y), touch(k, false), hand(x, y, 0.0)]),
                json!([vis(k, x, y), touch(k, true), hand(x, y, 1.0)]),
                json!([vis(k, x, y), touch(k, true)]),
            ),
            2 => (
                json!({"name": "reach", "args": [tx, ty]}),
                json!([vis(k, x, y), touch(k, true), grip(1.0)]),
                json!([vis(k, tx, ty), touch(k, true), hand(tx, ty, 1.0)]),
                json!([vis(k, x, y), vis(k, tx, ty)]),
            ),
            _ => (
                json!({"name": "release", "args": []}),
                json!([vis(k, x, y), touch(k, true), hand(x, y, 1.0)]),
                json!([vis(k, x, y), touch(k, false), hand(x, y, 0.0)]),
                json!([touch(k, false)]),
            ),
        };
        let acts = rng.below(4);
        schemas.push(json!({
            "action": action, "pre": pre, "post": post, "focus": focus,
            "activations": acts, "successes": acts, "last_run": if acts > 0 { rng.below(1000) + 1 } else { 0 },
        }));
    }
    for (i, s) in schemas.iter_mut().enumerate() {
        s["id"] = json!(i);
        for f in ["activations", "successes", "last_run"] {
            if s.get(f).is_none() {
                s[f] = json!(0);
            }
        }
    }
    let chains = chains(&mut rng, boot.bootstrap.len(), n);
    let data = json!({
        "version": 1, "time": 1000, "location_props": ["x", "y"],
        "schemas": schemas, "chains": chains, "stats": [],
    });
    serde_json::from_value(data).expect("a valid memory")
}

/// `DPS_BENCH_CHAINS=N`: N chains that have run (so the chain store keeps them all), each of
/// 2 to 5 learned schemas picked at random. They are mostly not paths of the graph, so the
/// chain search seldom finds them: what they measure is what a step pays for a chain store of
/// that size (issue 9: a step at 10^5 schemas and 10^5 chains), not scoring them.
fn chains(rng: &mut Rng, first_learned: usize, learned: usize) -> Vec<J> {
    let n: usize = std::env::var("DPS_BENCH_CHAINS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    if learned == 0 {
        return Vec::new();
    }
    (0..n)
        .map(|id| {
            let len = 2 + rng.below(4) as usize;
            let members: Vec<usize> = (0..len)
                .map(|_| first_learned + rng.below(learned as i64) as usize)
                .collect();
            let activations = 1 + rng.below(4);
            json!({
                "id": id, "members": members, "activations": activations,
                "successes": rng.below(activations + 1), "last_run": rng.below(1000) + 1,
                "motor": false, "failed_at": null,
            })
        })
        .collect()
}

fn world() -> common::Grid {
    let mut rng = Rng(42);
    let objects = (0..10)
        .map(|i| {
            let k = i % 4;
            common::obj(
                &format!("o{i}"),
                KINDS[k].0,
                KINDS[k].1,
                KINDS[k].2,
                true,
                rng.below(W),
                rng.below(W),
            )
        })
        .collect();
    common::Grid::new(W, W, (0, 0), objects, &["reach", "grasp", "release"])
}

fn config() -> AgentConfig {
    let mut boot = common::reach_bootstrap(W, W);
    boot.push(common::plain("grasp"));
    boot.push(common::plain("release"));
    let mut cfg = AgentConfig {
        bootstrap: boot,
        trace_candidates: Some(10),
        ..AgentConfig::default()
    };
    // `DPS_BENCH_SET=NAME=VALUE,...`: readings other than the default's, to compare their cost.
    for kv in std::env::var("DPS_BENCH_SET")
        .unwrap_or_default()
        .split(',')
    {
        if let Some((k, v)) = kv.split_once('=') {
            cfg.readings
                .set(k, v)
                .expect("DPS_BENCH_SET: a reading and a value");
        }
    }
    cfg
}

fn selection_step(c: &mut Criterion) {
    let cfg = config();
    let g = world();
    let n = std::env::var("DPS_BENCH_SCHEMAS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let t = std::time::Instant::now();
    let mem = memory(n, &cfg);
    let t1 = t.elapsed();
    let agent = Agent::with_memory(cfg, g.spec().clone(), mem);
    println!(
        "memory: {} schemas (built {:?}, loaded {:?})",
        agent.memory().schemas().len(),
        t1,
        t.elapsed() - t1
    );
    {
        let mut a = agent.clone();
        let mut cfg2 = a.config().clone();
        cfg2.trace_candidates = None;
        let mut a2 = Agent::with_memory(cfg2, g.spec().clone(), a.memory().clone());
        let mut g2 = g.clone();
        let t = std::time::Instant::now();
        let st = a2.step(&mut g2).expect("step");
        let chains = st
            .candidates
            .iter()
            .filter(|c| c.kind == dps::agent::StepKind::Chain)
            .count();
        println!(
            "one step: {:?}, {} candidates ({} chains), chose {} {:?}",
            t.elapsed(),
            st.candidates.len(),
            chains,
            st.id,
            st.actions.iter().map(|a| a.to_string()).collect::<Vec<_>>()
        );
        let _ = a.step(&mut g.clone());
    }
    // `DPS_BENCH_PROFILE=continue:N`: N steps of continuing play, for an instruction count
    // (the same steps whatever the build, unlike criterion's iteration count).
    if let Some(n) = std::env::var("DPS_BENCH_PROFILE")
        .ok()
        .and_then(|v| v.strip_prefix("continue:")?.parse::<usize>().ok())
    {
        use std::hash::{Hash, Hasher};
        let (mut a, mut w) = (agent.clone(), g.clone());
        // A hash of every step as it prints, so that two builds can be seen to play alike.
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let t = std::time::Instant::now();
        for _ in 0..n {
            let st = a.step(&mut w).expect("step");
            format!("{st:?}").hash(&mut h);
        }
        println!(
            "{n} steps of continuing play: {:?}; {} schemas, {} chains, steps hash {:016x}",
            t.elapsed(),
            a.memory().schemas().len(),
            a.memory().chains().len(),
            h.finish()
        );
        std::process::exit(0);
    }
    if std::env::var("DPS_BENCH_PROFILE").is_ok() {
        let mut clones: Vec<_> = (0..30).map(|_| (agent.clone(), g.clone())).collect();
        let t = std::time::Instant::now();
        for (a, g) in clones.iter_mut() {
            a.step(g).expect("step");
        }
        println!("30 steps: {:?}", t.elapsed());
        std::process::exit(0);
    }
    let mut group = c.benchmark_group("agent");
    group.sample_size(20);
    // The same agent plays on: each iteration is one step of continuing play (it may learn).
    let mut a = agent.clone();
    let mut w = g.clone();
    group.bench_function("step with 100k schemas (continuing play)", |b| {
        b.iter(|| a.step(&mut w).expect("step"))
    });
    println!(
        "after the benchmark: {} schemas, {} chains, time {}",
        a.memory().schemas().len(),
        a.memory().chains().len(),
        a.memory().time()
    );
    group.bench_function("step with 100k schemas (fresh copy each time)", |b| {
        b.iter_batched(
            || (agent.clone(), g.clone()),
            // Return the agent so that dropping it is not timed.
            |(mut a, mut g)| {
                let st = a.step(&mut g).expect("step");
                (a, g, st)
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn long_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("agent");
    group.sample_size(10);
    group.bench_function("long run, 500 steps (5x5, three objects and a hole)", |b| {
        b.iter(|| {
            let mut g = common::Grid::new(
                5,
                5,
                (0, 0),
                vec![
                    common::obj("cube", "red", "cube", "hard", true, 1, 3),
                    common::obj("ball", "blue", "ball", "soft", true, 4, 4),
                    common::obj("cube2", "green", "cube", "hard", true, 0, 2),
                    common::obj("hole", "black", "cube", "none", false, 3, 1),
                ],
                &["reach", "grasp", "release"],
            );
            let (_, cfg) = common::exp2();
            let mut a = Agent::new(cfg, g.spec().clone());
            for i in 0..500u32 {
                a.step(&mut g).expect("step");
                // Put dropped objects back, so play goes on.
                for o in g.objects.iter_mut() {
                    if !o.present {
                        o.present = true;
                        o.x = (i % 5) as i64;
                        o.y = 4 - (i % 5) as i64;
                    }
                }
            }
            (a.memory().schemas().len(), a.memory().chains().len())
        })
    });
    group.finish();
}

criterion_group!(benches, selection_step, long_run);
criterion_main!(benches);
