//! Issue 9's memory figures outside criterion, for profiling (`--ignored`): load and save of
//! Experiment 2's learned schemas repeated to `DPS_SCHEMAS` (default 10^4) schemas
//! (`DPS_SHAPE=regions`: each copy with its own hole), and the links of both shapes.

#[path = "../benches/support/memories.rs"]
mod memories;

use dps::agent::Memory;

#[test]
#[ignore = "a timing, not a check: run with --release --ignored --nocapture"]
fn load_and_save_times() {
    let n: usize = std::env::var("DPS_SCHEMAS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let base = memories::exp2_memory();
    let text = match std::env::var("DPS_MEMORY_FILE") {
        Ok(path) if std::path::Path::new(&path).exists() => {
            std::fs::read_to_string(&path).expect("the memory file")
        }
        other => {
            let mem = if std::env::var("DPS_SHAPE").is_ok_and(|s| s == "regions") {
                memories::exp2_regions(&base, n)
            } else {
                memories::exp2_repeated(&base, n)
            };
            let text = serde_json::to_string(&mem).expect("json");
            if let Ok(path) = other {
                std::fs::write(&path, &text).expect("writes");
            }
            text
        }
    };
    let reps: usize = std::env::var("DPS_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    for _ in 0..reps {
        let t = std::time::Instant::now();
        let m: Memory = serde_json::from_str(&text).expect("loads");
        let load = t.elapsed();
        let t = std::time::Instant::now();
        let saved = serde_json::to_string(&m).expect("saves");
        let save = t.elapsed();
        eprintln!(
            "{} schemas ({} bytes): load {load:?}, save {save:?}",
            m.schemas().len(),
            saved.len()
        );
    }
}

#[test]
#[ignore = "a figure, not a check: run with --release --ignored --nocapture"]
fn links_per_size() {
    let base = memories::exp2_memory();
    let s = memories::scenario("experiment-2-sim");
    let world = dps::world::World::new(&s, 1);
    let spec = dps::body::Body::spec(&world).clone();
    for n in [100usize, 300, 1000, 3000] {
        for (shape, j) in [
            ("hole fixed", memories::exp2_repeated(&base, n)),
            ("regions", memories::exp2_regions(&base, n)),
        ] {
            let mem: dps::agent::Memory = serde_json::from_value(j).expect("loads");
            let agent = dps::agent::Agent::with_memory(s.agent.clone(), spec.clone(), mem);
            eprintln!(
                "{shape}: {} schemas: {} links",
                agent.memory().schemas().len(),
                agent.graph().edges.len()
            );
        }
    }
}
