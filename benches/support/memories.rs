//! Memories for the scale benchmarks and tests: Experiment 2's learned schemas repeated over
//! the cells of a grid (the memory that exploded on `--memory-in`, issue 9).

use serde_json::{Value as J, json};

use dps::agent::Memory;
use dps::experiment::run::RunOptions;
use dps::experiment::sim::simulate;
use dps::model::{self, Scenario};

/// A shipped scenario, checked.
pub fn scenario(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.dps", env!("CARGO_MANIFEST_DIR"));
    match model::load(std::path::Path::new(&path)) {
        Ok(s) => s,
        Err(d) => panic!("{name} does not check:\n{d}"),
    }
}

/// The memory Experiment 2 (simulator, seed 1) learns, as saved JSON.
pub fn exp2_memory() -> J {
    let s = scenario("experiment-2-sim");
    let options = RunOptions::default();
    let (agent, _) = simulate(&s, s.agent.clone(), None, 1, &options).expect("experiment 2 runs");
    serde_json::to_value(agent.memory()).expect("a memory serialises")
}

/// Move the cube's perceptions (red visual), the hand's position and a reach's target by
/// (dx, dy); the hole too with `hole`, otherwise it stays where it is.
fn shift(v: &mut J, dx: i64, dy: i64, hole: bool) {
    let moves = |p: &J| {
        let s = p["sensor"].as_str().unwrap_or("");
        (s == "visual" && (hole || p["props"]["colour"] == "red"))
            || (s == "proprioception" && p["props"].get("x").is_some())
    };
    for part in ["pre", "post", "focus"] {
        let Some(pats) = v[part].as_array_mut() else {
            continue;
        };
        for p in pats.iter_mut() {
            if moves(p) {
                let x = p["props"]["x"].as_i64().unwrap_or(0);
                let y = p["props"]["y"].as_i64().unwrap_or(0);
                p["props"]["x"] = json!(x + dx);
                p["props"]["y"] = json!(y + dy);
            }
        }
    }
    if v["action"]["name"] == "reach"
        && let Some(args) = v["action"]["args"].as_array_mut()
        && args.len() == 2
    {
        let x = args[0].as_i64().unwrap_or(0);
        let y = args[1].as_i64().unwrap_or(0);
        args[0] = json!(x + dx);
        args[1] = json!(y + dy);
    }
}

/// At least `n` learned schemas: Experiment 2's learned ones, copied with the cube (and the
/// hand) moved to one more cell of an ever larger grid per copy; its bootstrap schemas and
/// statistics once; no chains. The hole stays where it is, so the schemas that carry the cube
/// to it (their preconditions are the hole and a closed hand) are the same in every copy and
/// every grasp links to all of them: the links grow with the square of the copies.
pub fn exp2_repeated(base: &J, n: usize) -> J {
    repeated(base, n, false)
}

/// [`exp2_repeated`] with the hole moved too: every copy is its own 5 × 5 world in a grid of
/// them, so the links grow with the copies (a memory learned in many separate places).
#[allow(dead_code)]
pub fn exp2_regions(base: &J, n: usize) -> J {
    repeated(base, n, true)
}

fn repeated(base: &J, n: usize, hole: bool) -> J {
    let schemas = base["schemas"].as_array().cloned().unwrap_or_default();
    let (boot, learned): (Vec<J>, Vec<J>) = schemas
        .into_iter()
        .partition(|s| s["bootstrap"].as_bool().unwrap_or(false));
    let mut out = boot;
    let copies = n.div_ceil(learned.len().max(1));
    let side = (copies as f64).sqrt().ceil() as i64;
    for c in 0..copies as i64 {
        let (dx, dy) = (c % side, c / side);
        for s in &learned {
            let mut s = s.clone();
            shift(&mut s, dx * 5, dy * 5, hole);
            out.push(s);
        }
    }
    for (i, s) in out.iter_mut().enumerate() {
        s["id"] = json!(i);
    }
    let mut m = base.clone();
    m["schemas"] = J::Array(out);
    m["chains"] = json!([]);
    m
}

/// [`exp2_repeated`] as a loaded memory.
#[allow(dead_code)]
pub fn exp2_repeated_memory(base: &J, n: usize) -> Memory {
    serde_json::from_value(exp2_repeated(base, n)).expect("a valid memory")
}
