//! `dps report`: one self-contained HTML page per run (or per `dps eval`/`dps sweep` output).
//!
//! The page holds its data as one JSON block and draws everything itself with the inlined
//! script (`report.js`, written for dps; no library, nothing fetched at view time): the
//! header, an excitation timeline on a canvas (per pixel column once executions outnumber
//! pixels, so 10^5 executions draw as fast as 10^3), a filterable table of executions whose
//! rows open every candidate's terms and the reasons `output::explain` gives, and the learned
//! graph (SVG, pan/zoom, click a node). [`RunReport`] is fed records as they stream and keeps
//! a compact form of each: the page's own data, bounded per execution by [`MAX_CANDIDATES`].

use std::collections::{BTreeMap, HashMap};

use serde_json::{Value, json};

use super::explain::{self, Context, History};
use crate::agent::graph::SchemaGraph;
use crate::experiment::trace::{Header, Record, StageEnd};

const STYLE: &str = include_str!("report.css");
const SCRIPT: &str = include_str!("report.js");
const SUMMARY_SCRIPT: &str = include_str!("summary.js");

/// The most candidates kept per execution (the most excited); the page says how many more
/// there were. Experiment 2 has at most 30; a world with thousands of chains would otherwise
/// make a page of hundreds of MB.
pub const MAX_CANDIDATES: usize = 40;

/// Candidates kept in all: a long run keeps fewer per execution (at least [`MIN_CANDIDATES`]),
/// so that 10^4 executions stay a page of a few MB.
pub const CANDIDATE_BUDGET: usize = 100_000;

/// The fewest candidates kept per execution, however long the run.
pub const MIN_CANDIDATES: usize = 8;

/// Strings used many times (ids, actions, stage names) are stored once.
#[derive(Default)]
struct Strings {
    list: Vec<String>,
    index: HashMap<String, usize>,
}

impl Strings {
    fn id(&mut self, s: &str) -> usize {
        if let Some(i) = self.index.get(s) {
            return *i;
        }
        self.list.push(s.to_string());
        self.index.insert(s.to_string(), self.list.len() - 1);
        self.list.len() - 1
    }

    fn ids(&mut self, xs: &[String]) -> Vec<u32> {
        xs.iter().map(|x| self.id(x) as u32).collect()
    }
}

/// One execution as the page needs it: ids into the string table, scores in ten-thousandths.
struct Compact {
    step: u32,
    stage: u32,
    id: u32,
    actions: u32,
    mode: u8,
    excitation: i32,
    success: bool,
    learned: String,
    /// The most excited candidates: id, actions, excitation, similarity, novelty,
    /// habituation, λ.
    candidates: Vec<[i32; 7]>,
    /// The winner's place among `candidates`, if kept.
    winner: Option<usize>,
    /// How many candidates there were.
    all: usize,
    why: Vec<u32>,
    outcome: Vec<u32>,
    changes: Vec<u32>,
    members: Vec<(u32, bool, Option<bool>)>,
    /// The weights it was chosen with, when `adapt` rules moved them (in ten-thousandths:
    /// similarity, novelty, object, schema).
    weights: Option<[i32; 4]>,
}

/// A report being built from a run's records.
#[derive(Default)]
pub struct RunReport {
    header: Option<Header>,
    ends: Vec<StageEnd>,
    strings: Strings,
    steps: Vec<Compact>,
    /// Candidates kept per execution now (shrinks as the run grows).
    keep: Option<usize>,
    kept: usize,
    history: History,
    diffs: Option<BTreeMap<String, crate::agent::excitation::ChainStatics>>,
}

/// Four decimals as a whole number of ten-thousandths: what the page shows, in a third of
/// the characters of the trace's twelve decimals.
fn q4(x: f64) -> i32 {
    if x.is_finite() {
        (x * 1e4)
            .round()
            .clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    } else {
        0
    }
}

impl RunReport {
    /// A report whose chains' `Diff` is read exactly from the memory the run ended with.
    pub fn with_memory(memory: Option<&crate::agent::Memory>) -> RunReport {
        RunReport {
            diffs: memory.map(explain::chain_diffs),
            ..RunReport::default()
        }
    }

    /// How many executions it holds.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    fn keep(&self) -> usize {
        self.keep.unwrap_or(MAX_CANDIDATES)
    }

    /// Take in one record, in trace order.
    pub fn add(&mut self, r: &Record) {
        match r {
            Record::Header(h) => self.header = Some(h.clone()),
            Record::StageEnd(e) => self.ends.push(e.clone()),
            Record::Step(s) => {
                let ctx = Context {
                    header: self.header.as_ref(),
                    diffs: self.diffs.as_ref(),
                };
                let e = explain::explain(&ctx, s, &self.history);
                self.history.add(s);
                let keep = self.keep();
                let st = &mut self.strings;
                let candidates: Vec<[i32; 7]> = s
                    .candidates
                    .iter()
                    .take(keep)
                    .map(|c| {
                        [
                            st.id(&c.id) as i32,
                            st.id(&c.actions.join(" → ")) as i32,
                            q4(c.excitation),
                            q4(c.similarity),
                            q4(c.novelty),
                            q4(c.habituation),
                            q4(c.lambda),
                        ]
                    })
                    .collect();
                let winner = e
                    .rows
                    .iter()
                    .position(|r| r.winner)
                    .filter(|w| *w < candidates.len());
                let why = st.ids(&e.why);
                let outcome = st.ids(&e.outcome);
                let changes = st.ids(&e.changes);
                let compact = Compact {
                    step: s.step,
                    stage: st.id(&s.stage) as u32,
                    id: st.id(&s.id) as u32,
                    actions: st.id(&s.actions.join(" → ")) as u32,
                    mode: match s.mode.as_str() {
                        "reflex" => 1,
                        "motor" => 2,
                        _ => 0,
                    },
                    excitation: q4(s.excitation),
                    success: s.success,
                    learned: s.learned.join(" "),
                    winner,
                    all: s.candidates.len(),
                    why,
                    outcome,
                    changes,
                    members: s
                        .members
                        .iter()
                        .map(|m| (st.id(&m.id) as u32, m.ran, m.success))
                        .collect(),
                    candidates,
                    weights: s
                        .weights
                        .map(|w| [q4(w.similarity), q4(w.novelty), q4(w.object), q4(w.schema)]),
                };
                self.kept += compact.candidates.len();
                self.steps.push(compact);
                // Over twice the budget: every execution keeps its share of it from now on.
                if self.kept > 2 * CANDIDATE_BUDGET {
                    self.shrink();
                }
            }
        }
    }

    fn shrink(&mut self) {
        let keep =
            (CANDIDATE_BUDGET / self.steps.len().max(1)).clamp(MIN_CANDIDATES, MAX_CANDIDATES);
        self.keep = Some(keep);
        self.kept = 0;
        for s in &mut self.steps {
            s.candidates.truncate(keep);
            s.winner = s.winner.filter(|w| *w < keep);
            self.kept += s.candidates.len();
        }
    }

    /// The page, titled by the scenario's file name (`fallback` for a trace without a header).
    /// `graph` is the learned graph (from the agent at the end of the run or a saved memory);
    /// without it the page says how to get one.
    pub fn to_html(&mut self, fallback: &str, graph: Option<&SchemaGraph>) -> String {
        let title = self
            .header
            .as_ref()
            .and_then(|h| {
                std::path::Path::new(&h.scenario)
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
            })
            .unwrap_or_else(|| fallback.to_string());
        let title = title.as_str();
        if self.kept > CANDIDATE_BUDGET {
            self.shrink();
        }
        let header = self.header.as_ref().map(|h| {
            json!({
                "text": explain::header_text(h),
                "fields": h,
            })
        });
        let steps: Vec<Value> = self
            .steps
            .iter()
            .map(|s| {
                json!([
                    s.step,
                    s.stage,
                    s.id,
                    s.actions,
                    s.mode,
                    s.excitation,
                    s.success,
                    s.learned,
                    s.candidates.concat(),
                    s.winner.map_or(-1, |w| w as i64),
                    s.all,
                    s.why,
                    s.outcome,
                    s.changes,
                    s.members,
                    s.weights,
                ])
            })
            .collect();
        let data = json!({
            "title": title,
            "header": header,
            "ends": self.ends,
            "strings": self.strings.list,
            "steps": steps,
            "kept": self.keep(),
            "graph": graph.map(graph_data),
        });
        page(title, &data, SCRIPT)
    }
}

/// The learned graph as the page draws it: the schemas that were used (unused bootstrap
/// schemas left out, as `dps graph` does), the chains that ran, and a layered layout.
fn graph_data(g: &SchemaGraph) -> Value {
    let mut g = g.clone();
    super::dot::prune_unused_bootstrap(&mut g);
    let ran: Vec<&crate::agent::graph::GraphChain> =
        g.chains.iter().filter(|c| c.activations > 0).collect();
    let hidden = g.chains.len() - ran.len();
    let pos = layout(&g);
    let nodes: Vec<Value> = g
        .nodes
        .iter()
        .map(|n| {
            let (x, y) = pos.get(&n.id).copied().unwrap_or((0.0, 0.0));
            json!({
                "id": n.id, "kind": "schema", "label": n.action, "x": x, "y": y,
                "pre": n.pre, "post": n.post, "activations": n.activations,
                "successes": n.successes, "generalised": n.generalised, "bootstrap": n.bootstrap,
            })
        })
        .collect();
    let right = pos.values().map(|p| p.0).fold(0.0, f64::max) + COLUMN;
    let actions: HashMap<&str, &str> = g
        .nodes
        .iter()
        .map(|n| (n.id.as_str(), n.action.as_str()))
        .collect();
    let chains: Vec<Value> = ran
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let label: Vec<&str> = c
                .members
                .iter()
                .map(|m| actions.get(m.as_str()).copied().unwrap_or(m.as_str()))
                .collect();
            json!({
                "id": c.id, "kind": "chain", "label": label.join(" → "),
                "x": right, "y": i as f64 * ROW, "members": c.members,
                "activations": c.activations, "successes": c.successes, "motor": c.motor_program,
            })
        })
        .collect();
    json!({
        "nodes": nodes,
        "chains": chains,
        "edges": g.edges.iter().map(|e| [&e.from, &e.to]).collect::<Vec<_>>(),
        "hidden_chains": hidden,
    })
}

const COLUMN: f64 = 260.0;
const ROW: f64 = 64.0;

/// Schemas in layers: the first layer holds those no link leads to (or, in a cycle, the
/// lowest id), each next layer what links lead to from the one before; within a layer in id
/// order. Deterministic, and linear in nodes and links.
fn layout(g: &SchemaGraph) -> BTreeMap<String, (f64, f64)> {
    let idx: HashMap<&str, usize> = g
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| (n.id.as_str(), i))
        .collect();
    let n = g.nodes.len();
    let mut out_edges: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut incoming = vec![0usize; n];
    for e in &g.edges {
        if let (Some(&a), Some(&b)) = (idx.get(e.from.as_str()), idx.get(e.to.as_str()))
            && a != b
        {
            out_edges[a].push(b);
            incoming[b] += 1;
        }
    }
    let mut layer: Vec<Option<usize>> = vec![None; n];
    let mut queue = std::collections::VecDeque::new();
    for i in 0..n {
        if incoming[i] == 0 {
            layer[i] = Some(0);
            queue.push_back(i);
        }
    }
    let mut next_root = 0;
    loop {
        while let Some(i) = queue.pop_front() {
            let l = layer[i].unwrap_or(0);
            for &j in &out_edges[i] {
                if layer[j].is_none() {
                    layer[j] = Some(l + 1);
                    queue.push_back(j);
                }
            }
        }
        // Whatever only a cycle reaches starts a layer of its own.
        while next_root < n && layer[next_root].is_some() {
            next_root += 1;
        }
        if next_root >= n {
            break;
        }
        layer[next_root] = Some(0);
        queue.push_back(next_root);
    }
    let mut rows: BTreeMap<usize, usize> = BTreeMap::new();
    let mut pos = BTreeMap::new();
    for (i, node) in g.nodes.iter().enumerate() {
        let l = layer[i].unwrap_or(0);
        let r = rows.entry(l).or_insert(0);
        pos.insert(node.id.clone(), (l as f64 * COLUMN, *r as f64 * ROW));
        *r += 1;
    }
    pos
}

/// The HTML around a data block and a script.
fn page(title: &str, data: &Value, script: &str) -> String {
    // `</` cannot end the data block early; U+2028/9 are fine in JSON and in script blocks.
    let json = data.to_string().replace("</", "<\\/");
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{}</title><style>{STYLE}</style></head>\n<body>\
         <script>window.onerror=function(m,s,l,c){{var d=document.createElement('pre');\
         d.id='script-error';d.textContent='script error: '+m+' (line '+l+')';\
         document.body.insertBefore(d,document.body.firstChild);}};</script>\n\
         <script type=\"application/json\" id=\"data\">{json}</script>\n\
         <script>{script}</script>\n</body></html>\n",
        html_escape(title)
    )
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// What a summary page is made from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SummaryKind {
    /// `dps eval --json`: `world`, `run` and `total` lines.
    Eval,
    /// `dps sweep --json`: one line per point.
    Sweep,
}

/// A page of worlds × settings from `dps eval --json` or `dps sweep --json` lines. Sweep
/// points are summarised (executions, chains, successes per stage), not copied whole.
pub fn summary_html(title: &str, kind: SummaryKind, lines: &[Value]) -> String {
    let rows: Vec<Value> = match kind {
        SummaryKind::Eval => lines.to_vec(),
        SummaryKind::Sweep => lines.iter().map(sweep_point).collect(),
    };
    let data = json!({
        "title": title,
        "kind": match kind { SummaryKind::Eval => "eval", SummaryKind::Sweep => "sweep" },
        "rows": rows,
    });
    page(title, &data, SUMMARY_SCRIPT)
}

/// One sweep point in a few numbers per stage.
fn sweep_point(p: &Value) -> Value {
    let mut stages: Vec<(String, Value)> = Vec::new();
    for s in p["steps"].as_array().map(Vec::as_slice).unwrap_or_default() {
        let name = s["stage"].as_str().unwrap_or("?").to_string();
        let i = match stages.iter().position(|(n, _)| *n == name) {
            Some(i) => i,
            None => {
                stages.push((
                    name.clone(),
                    json!({"stage": name, "executions": 0, "chains": 0, "successes": 0, "first": Value::Null}),
                ));
                stages.len() - 1
            }
        };
        let st = &mut stages[i].1;
        st["executions"] = json!(st["executions"].as_u64().unwrap_or(0) + 1);
        if s["kind"] == "chain" {
            st["chains"] = json!(st["chains"].as_u64().unwrap_or(0) + 1);
        }
        if s["success"] == true {
            st["successes"] = json!(st["successes"].as_u64().unwrap_or(0) + 1);
        }
        if st["first"].is_null() {
            st["first"] = s["actions"].clone();
        }
    }
    json!({
        "point": p["point"],
        "excitation": p["excitation"],
        "weights": p["weights"],
        "stages": stages.into_iter().map(|(_, v)| v).collect::<Vec<_>>(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::graph::{GraphEdge, GraphNode};

    fn node(id: &str) -> GraphNode {
        GraphNode {
            id: id.into(),
            action: "a".into(),
            pre: vec![],
            post: vec![],
            activations: 1,
            successes: 1,
            generalised: false,
            bootstrap: false,
        }
    }

    #[test]
    fn layers_follow_the_links_and_cycles_start_their_own() {
        let edge = |a: &str, b: &str| GraphEdge {
            from: a.into(),
            to: b.into(),
        };
        // s1 → s2 → s3 → s2 (a cycle), s4 alone, s5 ↔ s6 (only a cycle reaches them).
        let g = SchemaGraph {
            nodes: ["s1", "s2", "s3", "s4", "s5", "s6"]
                .iter()
                .map(|n| node(n))
                .collect(),
            edges: vec![
                edge("s1", "s2"),
                edge("s2", "s3"),
                edge("s3", "s2"),
                edge("s5", "s6"),
                edge("s6", "s5"),
            ],
            chains: vec![],
        };
        let p = layout(&g);
        let at = |id: &str| p.get(id).copied().unwrap_or((-1.0, -1.0));
        assert_eq!(at("s1"), (0.0, 0.0));
        assert_eq!(at("s4"), (0.0, ROW));
        assert_eq!(at("s2"), (COLUMN, 0.0));
        assert_eq!(at("s3"), (2.0 * COLUMN, 0.0));
        // s5 is the lowest id left: a root of its own, below s4; s6 one layer on.
        assert_eq!(at("s5"), (0.0, 2.0 * ROW));
        assert_eq!(at("s6"), (COLUMN, ROW));
    }

    /// Execution `n` of a run that only grasps.
    fn grasp_step(
        n: u32,
        candidates: Vec<crate::experiment::trace::CandidateRecord>,
        weights: Option<crate::experiment::trace::HeaderWeights>,
    ) -> Record {
        Record::Step(crate::experiment::trace::StepRecord {
            stage: "play".into(),
            step: n,
            kind: "schema".into(),
            id: "s0".into(),
            actions: vec!["grasp".into()],
            mode: "single".into(),
            excitation: 1.0,
            success: true,
            learned: vec![],
            weights,
            members: vec![],
            before: BTreeMap::new(),
            world: BTreeMap::new(),
            candidates,
        })
    }

    #[test]
    fn long_runs_keep_fewer_candidates_each() {
        let mut r = RunReport::default();
        let cand = |i: usize| crate::experiment::trace::CandidateRecord {
            id: format!("s{i}"),
            kind: "schema".into(),
            actions: vec!["grasp".into()],
            excitation: 1.0 - i as f64 / 100.0,
            similarity: 0.0,
            novelty: 0.0,
            habituation: 0.0,
            lambda: 0.0,
        };
        let steps = 6_000;
        for n in 1..=steps {
            r.add(&grasp_step(n, (0..50).map(cand).collect(), None));
        }
        let html = r.to_html("t", None);
        // 100,000 / 6,000 = 16 per execution (not the 40 a short run keeps).
        assert_eq!(r.keep(), 16);
        assert!(r.steps.iter().all(|s| s.candidates.len() == 16));
        assert!(r.steps.iter().all(|s| s.all == 50 && s.winner == Some(0)));
        assert!(html.contains("\"kept\":16"));
    }

    #[test]
    fn a_step_chosen_with_adapted_weights_carries_them() {
        let mut r = RunReport::default();
        let w = crate::experiment::trace::HeaderWeights {
            similarity: 0.504,
            novelty: 0.496,
            object: 0.5,
            schema: 0.5,
        };
        r.add(&grasp_step(1, vec![], None));
        r.add(&grasp_step(2, vec![], Some(w)));
        let html = r.to_html("t", None);
        // The 16th field of a step: the weights in ten-thousandths, or null without rules.
        assert!(html.contains("[],null]"), "step 1 has no adapted weights");
        assert!(
            html.contains("[],[5040,4960,5000,5000]]"),
            "step 2 carries them"
        );
    }
}
