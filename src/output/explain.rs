//! Why the agent chose what it chose: one execution of a trace, every candidate's terms, and
//! the choice in words. `dps explain` prints it; `dps report` shows it when a row is clicked.
//!
//! Everything here is read back from the trace (the terms of eqs. 1–8 each candidate was
//! scored with, the header's weights and readings, the earlier records): nothing is re-run.
//! The excitation of a schema is `ω3 (ω1 S + ω2 (N − H)) + ω4 λ` (eqs. 6, 8; the object part is
//! the mean over the objects aimed at, so the means of the terms add up the same way); a
//! chain's under `chain: diff` is `min(Diff / 2 len, 1) · λ` with `λ = recency · C_r`
//! (Alg. 1 lines 28–41, docs/model.md), so its `Diff` is read back as `excitation / λ · 2 len`.

use std::collections::{BTreeMap, HashMap};

use serde::Serialize;

use crate::agent::config::Diff;
use crate::agent::excitation::ChainStatics;
use crate::experiment::trace::{CandidateRecord, Header, HeaderWeights, StepRecord};

/// Excitations closer than this are equal: the agent's tie (1e-12) plus the trace's rounding
/// to 12 decimals.
const TIE: f64 = 3e-12;

/// What the earlier records of a trace say about each schema and chain: how often it ran, how
/// often it succeeded, when it last ran and last failed.
#[derive(Clone, Debug, Default)]
pub struct History {
    seen: HashMap<String, Seen>,
    /// Chains that failed, most recent last: (step, id, actions).
    failures: Vec<(u32, String, Vec<String>)>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Seen {
    runs: u32,
    successes: u32,
    last: u32,
}

impl History {
    /// Take one executed step into account (call it in trace order, after explaining it).
    pub fn add(&mut self, s: &StepRecord) {
        let mut count = |id: &str, ok: bool, step: u32| {
            let e = self.seen.entry(id.to_string()).or_default();
            e.runs += 1;
            e.successes += u32::from(ok);
            e.last = step;
        };
        count(&s.id, s.success, s.step);
        for m in s.members.iter().filter(|m| m.ran) {
            // A motor program's unchecked members count as successes when the whole succeeds.
            count(&m.id, m.success.unwrap_or(s.success), s.step);
        }
        if s.kind == "chain" && !s.success {
            // The whole chain's actions (a reflex that stopped sent only some of them).
            let actions = s
                .candidates
                .iter()
                .find(|c| c.kind == "chain" && c.id == s.id)
                .map_or_else(|| s.actions.clone(), |c| c.actions.clone());
            self.failures.push((s.step, s.id.clone(), actions));
            if self.failures.len() > 64 {
                self.failures.remove(0);
            }
        }
    }

    fn seen(&self, id: &str) -> Option<Seen> {
        self.seen.get(id).copied()
    }
}

/// One candidate as shown: its terms, and its excitation taken apart.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    #[serde(flatten)]
    pub candidate: CandidateRecord,
    /// This is what was executed.
    pub winner: bool,
    /// The weighted parts of its excitation, in the order of [`Parts::NAMES`].
    pub parts: Option<Parts>,
    /// What the trace says about it so far ("new", "ran 3×, 3 ok, last at 14").
    pub note: String,
}

/// A candidate's excitation as a sum (schema scale) or a product (a chain under `chain: diff`
/// or `authors`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "scale", rename_all = "snake_case")]
pub enum Parts {
    /// `ω3 ω1 S + ω3 ω2 N − ω3 ω2 H + ω4 λ` (+ what the object term adds besides the mean).
    Sum {
        similarity: f64,
        novelty: f64,
        habituation: f64,
        lambda: f64,
        /// Excitation not explained by the plain means (`object_term: mean_variance`).
        rest: f64,
    },
    /// `promise · λ`: `promise = min(Diff / 2 len, 1)`, `λ = recency · C_r`.
    Product { promise: f64, lambda: f64 },
}

/// One execution explained.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Explanation {
    pub step: u32,
    pub stage: String,
    pub kind: String,
    pub id: String,
    pub actions: Vec<String>,
    pub mode: String,
    pub excitation: f64,
    pub success: bool,
    /// The weights it was chosen with, when `adapt` rules changed them during the run (the
    /// terms are taken apart with these, not the header's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weights: Option<HeaderWeights>,
    /// Every candidate, best first, as the trace lists them.
    pub rows: Vec<Row>,
    /// Why the winner won, in sentences.
    pub why: Vec<String>,
    /// What happened when it ran.
    pub outcome: Vec<String>,
    /// What changed in the world: `entity.property: before → after`.
    pub changes: Vec<String>,
}

/// What explaining needs besides the step: the run's header (absent in version 1 traces) and,
/// when a memory is given, each chain's exact `Diff`.
#[derive(Clone, Debug, Default)]
pub struct Context<'a> {
    pub header: Option<&'a Header>,
    /// Chain id → Σ Diff over its links under each `diff` reading (from a saved memory;
    /// `chain_diffs`): the trace's header says which one its run used (a memory read on its
    /// own does not: it was saved by a run of any preset).
    pub diffs: Option<&'a BTreeMap<String, ChainStatics>>,
}

/// Each chain's `Diff` (Σ over its links), as the agent computes it.
pub fn chain_diffs(memory: &crate::agent::Memory) -> BTreeMap<String, ChainStatics> {
    memory
        .chains()
        .iter()
        .map(|c| {
            let members: Vec<&crate::agent::schema::Schema> =
                c.members.iter().map(|m| memory.schema(*m)).collect();
            (c.id.to_string(), ChainStatics::of(&members))
        })
        .collect()
}

impl Context<'_> {
    fn reading(&self, name: &str) -> Option<&str> {
        self.header
            .and_then(|h| h.readings.get(name))
            .map(String::as_str)
    }

    /// Whether this candidate's excitation is on the chain's own scale (a product).
    fn own_scale(&self, c: &CandidateRecord) -> bool {
        c.kind == "chain" && matches!(self.reading("chain"), Some("diff" | "authors"))
    }

    fn parts(&self, c: &CandidateRecord) -> Option<Parts> {
        let w = self.header?.weights;
        if self.own_scale(c) {
            let promise = if c.lambda > 0.0 {
                c.excitation / c.lambda
            } else {
                0.0
            };
            return Some(Parts::Product {
                promise: (promise * 1e12).round() / 1e12,
                lambda: c.lambda,
            });
        }
        let similarity = w.object * w.similarity * c.similarity;
        let novelty = w.object * w.novelty * c.novelty;
        let habituation = -w.object * w.novelty * c.habituation;
        let lambda = w.schema * c.lambda;
        let rest = c.excitation - (similarity + novelty + habituation + lambda);
        // Twelve decimals, as the trace's terms (and no `-0`).
        let r12 = |x: f64| (x * 1e12).round() / 1e12 + 0.0;
        Some(Parts::Sum {
            similarity: r12(similarity),
            novelty: r12(novelty),
            habituation: r12(habituation),
            lambda: r12(lambda),
            rest: if rest.abs() < 1e-9 { 0.0 } else { r12(rest) },
        })
    }

    /// A chain's `Diff`: exact from a memory, else read back from its terms under
    /// `chain: diff` (`None` when neither can tell).
    fn diff(&self, c: &CandidateRecord) -> Option<(u32, bool)> {
        if let Some(d) = self.diffs.and_then(|d| d.get(&c.id)) {
            // A trace from before the switch counted both ways.
            let reading = self.reading("diff").and_then(Diff::from_name);
            return Some((d.diff(reading.unwrap_or(Diff::Both)), true));
        }
        if self.reading("chain") != Some("diff") || c.lambda <= 0.0 {
            return None;
        }
        let promise = c.excitation / c.lambda;
        let len = c.actions.len().max(1) as f64;
        // A promise of 1 is capped: Diff is at least 2 len.
        Some(((promise * 2.0 * len).round() as u32, promise < 1.0 - 1e-9))
    }
}

/// Explain one step; `history` holds the steps before it.
pub fn explain(ctx: &Context<'_>, step: &StepRecord, history: &History) -> Explanation {
    // With `adapt` rules the step carries the weights it was scored with.
    let adapted;
    let local;
    let ctx = match (step.weights, ctx.header) {
        (Some(weights), Some(h)) => {
            adapted = Header {
                weights,
                ..h.clone()
            };
            local = Context {
                header: Some(&adapted),
                diffs: ctx.diffs,
            };
            &local
        }
        _ => ctx,
    };
    let winner = winner_index(step);
    let rows: Vec<Row> = step
        .candidates
        .iter()
        .enumerate()
        .map(|(i, c)| Row {
            candidate: c.clone(),
            winner: Some(i) == winner,
            parts: ctx.parts(c),
            note: note(ctx, c, history, step.step),
        })
        .collect();
    Explanation {
        step: step.step,
        stage: step.stage.clone(),
        kind: step.kind.clone(),
        id: step.id.clone(),
        actions: step.actions.clone(),
        mode: step.mode.clone(),
        excitation: step.excitation,
        success: step.success,
        weights: step.weights,
        why: why(ctx, step, winner, history),
        outcome: outcome(step),
        changes: changes(&step.before, &step.world),
        rows,
    }
}

/// The candidate that was executed: the same id and kind (and, for a schema whose several
/// bindings were scored, the same action).
fn winner_index(step: &StepRecord) -> Option<usize> {
    let same = |c: &&CandidateRecord| c.id == step.id && c.kind == step.kind;
    step.candidates
        .iter()
        .position(|c| same(&c) && (step.kind == "chain" || c.actions == step.actions))
        .or_else(|| step.candidates.iter().position(|c| same(&c)))
}

fn name(c: &CandidateRecord) -> String {
    format!("{} ({})", c.id, c.actions.join(" → "))
}

fn note(ctx: &Context<'_>, c: &CandidateRecord, h: &History, now: u32) -> String {
    let mut s = match h.seen(&c.id) {
        None => "new".to_string(),
        Some(x) => format!(
            "ran {}×, {} ok, last at {} of {}",
            x.runs, x.successes, x.last, now
        ),
    };
    if c.kind == "chain"
        && let Some((d, exact)) = ctx.diff(c)
    {
        let of = 2 * c.actions.len();
        s.push_str(&format!(
            "; Diff {}{d} of {of}",
            if exact || d < of as u32 { "" } else { "≥ " }
        ));
    }
    s
}

/// τ2 from a habituation (eq. 5 inverted: `τ2 = −ln(1 − H) / 5`); of a mean over keys it is
/// the τ2 one key would need for that habituation.
fn tau2(h: f64) -> Option<f64> {
    (h > 0.0 && h < 1.0).then(|| -(1.0 - h).ln() / 5.0)
}

fn f4(x: f64) -> String {
    format!("{x:.4}")
}

/// A difference: four decimals, or two significant digits when it is smaller than that.
fn gap(x: f64) -> String {
    if x.abs() < 5e-5 && x != 0.0 {
        format!("{x:.1e}")
    } else {
        f4(x)
    }
}

fn why(ctx: &Context<'_>, step: &StepRecord, winner: Option<usize>, h: &History) -> Vec<String> {
    let mut out = Vec::new();
    // Chains that failed recently are not candidates (section 2.2.1).
    let sit_out: u32 = ctx
        .reading("sit_out")
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let by_actions = ctx.reading("failure") == Some("actions");
    for (at, id, actions) in h.failures.iter().rev() {
        if *at < step.step && step.step - at <= sit_out {
            out.push(format!(
                "sit-out after failure: chain {id} ({}) failed at step {at}, so {} this step (section 2.2.1, sit_out {sit_out})",
                actions.join(" → "),
                if by_actions {
                    "it and every chain with its actions are not candidates"
                } else {
                    "it is not a candidate"
                },
            ));
        }
    }
    let cands = &step.candidates;
    let Some(w) = winner else {
        out.insert(
            0,
            if cands.is_empty() {
                "the trace has no candidates for this step (they are written with `--trace`)"
                    .to_string()
            } else {
                format!(
                    "{} was executed but is not among the {} candidates listed (`trace_candidates` cut the list)",
                    step.id,
                    cands.len()
                )
            },
        );
        return out;
    };
    let win = &cands[w];
    if ctx.header.is_none() {
        out.push(
            "this trace has no header (format version 1): the weights are unknown, so the excitations are not taken apart".to_string(),
        );
    }
    let runner = cands
        .iter()
        .enumerate()
        .find(|(i, _)| *i != w)
        .map(|(_, c)| c);
    let mut lead = Vec::new();
    match runner {
        None => lead.push(format!(
            "{} was the only candidate, at {}",
            name(win),
            f4(win.excitation)
        )),
        Some(r) if (win.excitation - r.excitation).abs() <= TIE => {
            lead.push(tie(ctx, step, win, r));
        }
        Some(r) => {
            lead.push(format!(
                "{} won with {}, {} above {} at {}",
                name(win),
                f4(win.excitation),
                gap(win.excitation - r.excitation),
                name(r),
                f4(r.excitation)
            ));
            lead.extend(decisive(ctx, win, r, h, step.step));
        }
    }
    if win.kind == "chain" {
        lead.push(chain_words(ctx, win, h, &step.mode));
    }
    lead.extend(out);
    lead
}

/// An equal excitation, decided as `agent::winner` decides it.
fn tie(ctx: &Context<'_>, step: &StepRecord, win: &CandidateRecord, r: &CandidateRecord) -> String {
    let equal = step
        .candidates
        .iter()
        .filter(|c| (c.excitation - win.excitation).abs() <= TIE)
        .count();
    let with = if equal > 2 {
        format!("{} others including {}", equal - 1, name(r))
    } else {
        name(r)
    };
    let rule = if win.kind == "chain" && r.kind == "schema" {
        "a chain wins an equal excitation (Alg. 1 line 42)".to_string()
    } else if win.kind == "chain" && win.actions.len() > r.actions.len() {
        "of equal chains the longer wins".to_string()
    } else if ctx.reading("ties") == Some("random") {
        format!(
            "equals are decided by a seeded random choice (ties: random, seed {} and the step)",
            ctx.header.map_or(0, |h| h.seed)
        )
    } else if ctx.reading("ties") == Some("action") {
        format!(
            "of equal bootstrap schemas the action declared first wins and a seeded random \
             choice picks where it is aimed (ties: action, seed {} and the step); of others \
             the older, lower id",
            ctx.header.map_or(0, |h| h.seed)
        )
    } else {
        format!(
            "equals go to the older, lower id (ties: age): {} before {}",
            win.id, r.id
        )
    };
    format!(
        "tie: {} and {with} are equal at {}; {rule}",
        name(win),
        f4(win.excitation)
    )
}

/// The terms that gave the winner its lead over the runner-up, largest first.
fn decisive(
    ctx: &Context<'_>,
    win: &CandidateRecord,
    r: &CandidateRecord,
    h: &History,
    now: u32,
) -> Vec<String> {
    let (
        Some(Parts::Sum {
            similarity: s1,
            novelty: n1,
            habituation: h1,
            lambda: l1,
            rest: x1,
        }),
        Some(Parts::Sum {
            similarity: s2,
            novelty: n2,
            habituation: h2,
            lambda: l2,
            rest: x2,
        }),
    ) = (ctx.parts(win), ctx.parts(r))
    else {
        if ctx.own_scale(win) != ctx.own_scale(r) {
            return vec![
                "under `chain: diff` a chain's excitation is on its own scale (Diff × recency × C_r) and is compared with the schemas' as it is (Alg. 1 line 42)".to_string(),
            ];
        }
        return Vec::new();
    };
    let margin = win.excitation - r.excitation;
    let mut terms: Vec<(f64, String)> = vec![
        (
            s1 - s2,
            format!(
                "more like what it has seen happen: similarity {} vs {}",
                f4(win.similarity),
                f4(r.similarity)
            ),
        ),
        (
            n1 - n2,
            format!(
                "more novel: novelty {} vs {}",
                f4(win.novelty),
                f4(r.novelty)
            ),
        ),
        (h1 - h2, {
            let t = tau2(r.habituation).map_or(String::new(), |t| format!(" (τ2 ≈ {t:.2})"));
            format!(
                "habituated: {} has habituation {}{t} vs {}",
                r.id,
                f4(r.habituation),
                f4(win.habituation)
            )
        }),
        (l1 - l2, {
            let last = |c: &CandidateRecord, first: bool| match h.seen(&c.id) {
                None => format!("{} never ran", c.id),
                Some(x) => format!(
                    "{} {} {}, {}/{} ok",
                    c.id,
                    if first { "last ran at" } else { "at" },
                    x.last,
                    x.successes,
                    x.runs
                ),
            };
            // A chain's λ (chain: eq8) is its chain term, not eq. 7.
            let what = if win.kind == "chain" || r.kind == "chain" {
                "a schema's λ is eq. 7, a chain's min(Diff/2len, 1) · recency · C_r · weakest S_r"
                    .to_string()
            } else {
                format!("eq. 7 at T_c {now}")
            };
            format!(
                "more reliable or longer unused: λ {} vs {} ({what}: {}; {})",
                f4(win.lambda),
                f4(r.lambda),
                last(win, true),
                last(r, false)
            )
        }),
        (
            x1 - x2,
            "the object term's spread (object_term: mean_variance)".to_string(),
        ),
    ];
    terms.sort_by(|a, b| b.0.total_cmp(&a.0));
    terms
        .into_iter()
        .filter(|(d, _)| *d > 1e-9 && *d >= 0.2 * margin)
        .take(2)
        .map(|(d, s)| format!("{s} (+{})", gap(d)))
        .collect()
}

fn chain_words(ctx: &Context<'_>, c: &CandidateRecord, h: &History, mode: &str) -> String {
    let len = c.actions.len();
    let diff = ctx.diff(c).map(|(d, exact)| {
        if d < 2 * len as u32 {
            format!("Diff {d} of {} changes", 2 * len)
        } else if exact {
            format!("Diff {d} of {} changes (capped at 1)", 2 * len)
        } else {
            format!(
                "Diff at least {} of {} changes (capped at 1)",
                2 * len,
                2 * len
            )
        }
    });
    let mut s = match h.seen(&c.id) {
        None => format!("new chain of {len}"),
        Some(x) => format!(
            "chain of {len}, run {}× before ({} ok, last at step {})",
            x.runs, x.successes, x.last
        ),
    };
    let fresh = h.seen(&c.id).is_none();
    match diff {
        Some(d) => s.push_str(&format!(": {d}")),
        // Never run: recency and C_r are 1, so a chain term of 1 is a promise of 1 with every
        // member reliable.
        None if fresh && (c.lambda - 1.0).abs() < 1e-9 => s.push_str(&format!(
            ": Diff at least {} of {} changes (the chain term min(Diff/2len, 1) is 1)",
            2 * len,
            2 * len
        )),
        None => s.push_str(&format!(
            ": chain term {} (min(Diff/2len, 1) · recency · C_r · weakest member's S_r)",
            f4(c.lambda)
        )),
    }
    if mode == "motor" {
        s.push_str("; it ran as a motor program (only the final state checked)");
    }
    s
}

fn outcome(step: &StepRecord) -> Vec<String> {
    let mut out = Vec::new();
    if step.kind == "chain" {
        let n = step.members.len();
        let words: Vec<String> = step
            .members
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let what = step.actions.get(i).map_or("", String::as_str);
                match (m.ran, m.success) {
                    (false, _) => format!("{} not run", m.id),
                    (true, Some(true)) => format!("{} {what} ✓", m.id),
                    (true, Some(false)) => format!("{} {what} ✗", m.id),
                    (true, None) => format!("{} {what} (not checked)", m.id),
                }
            })
            .collect();
        out.push(format!(
            "{} {} of {n} members: {}",
            if step.success {
                "succeeded:"
            } else {
                "failed:"
            },
            if step.mode == "motor" {
                "a motor program"
            } else {
                "a chain reflex"
            },
            words.join(", ")
        ));
    } else {
        out.push(if step.success {
            "succeeded: the world after matched its postconditions".to_string()
        } else {
            "failed: the world after did not match its postconditions".to_string()
        });
    }
    if !step.learned.is_empty() {
        out.push(format!("learned {}", step.learned.join(", ")));
    }
    out
}

type World = BTreeMap<String, BTreeMap<String, serde_json::Value>>;

/// `entity.property: before → after` for every value that changed; entities that came or went.
pub fn changes(before: &World, after: &World) -> Vec<String> {
    if before.is_empty() || after.is_empty() {
        return Vec::new();
    }
    let mut out = Vec::new();
    for (e, props) in after {
        match before.get(e) {
            None => out.push(format!("{e} appeared")),
            Some(was) => {
                for (k, v) in props {
                    match was.get(k) {
                        Some(w) if w == v => {}
                        Some(w) => {
                            out.push(format!("{e}.{k}: {} → {}", value_text(w), value_text(v)))
                        }
                        None => out.push(format!("{e}.{k}: → {}", value_text(v))),
                    }
                }
            }
        }
    }
    for e in before.keys().filter(|e| !after.contains_key(*e)) {
        out.push(format!("{e} is gone"));
    }
    out
}

/// A value as the language writes it: symbols without quotes.
pub fn value_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A world state in one line per entity (`cube: at [1,3], colour red, …`).
pub fn world_lines(world: &World) -> Vec<String> {
    world
        .iter()
        .map(|(e, props)| {
            let ps: Vec<String> = props
                .iter()
                .map(|(k, v)| format!("{k} {}", value_text(v)))
                .collect();
            format!("{e}: {}", ps.join(", "))
        })
        .collect()
}

/// The text `dps explain` prints for one step.
pub fn to_text(e: &Explanation, before: &World) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "step {} (stage {}): {} {} [{}], {} {}, excitation {}",
        e.step,
        e.stage,
        e.kind,
        e.id,
        e.actions.join(" → "),
        e.mode,
        if e.success { "succeeded" } else { "failed" },
        f4(e.excitation)
    );
    if let Some(w) = e.weights {
        let _ = writeln!(
            s,
            "  weights (adapted): similarity {} novelty {} object {} schema {}",
            f4(w.similarity),
            f4(w.novelty),
            f4(w.object),
            f4(w.schema)
        );
    }
    if !before.is_empty() {
        let _ = writeln!(s, "  world before:");
        for l in world_lines(before).iter().take(40) {
            let _ = writeln!(s, "    {l}");
        }
        if before.len() > 40 {
            let _ = writeln!(s, "    … and {} more entities", before.len() - 40);
        }
    }
    let _ = writeln!(
        s,
        "  {:<2}{:<7} {:<6} {:<34} {:>10} {:>10} {:>8} {:>11} {:>8}  note",
        "", "id", "kind", "actions", "excitation", "similarity", "novelty", "habituation", "λ"
    );
    for r in &e.rows {
        let c = &r.candidate;
        let mut actions = c.actions.join(" → ");
        if actions.chars().count() > 34 {
            actions = actions.chars().take(33).collect::<String>() + "…";
        }
        let _ = writeln!(
            s,
            "  {:<2}{:<7} {:<6} {:<34} {:>10.4} {:>10.4} {:>8.4} {:>11.4} {:>8.4}  {}",
            if r.winner { "▶" } else { "" },
            c.id,
            c.kind,
            actions,
            c.excitation,
            c.similarity,
            c.novelty,
            c.habituation,
            c.lambda,
            r.note
        );
    }
    let _ = writeln!(s, "  why:");
    for w in &e.why {
        let _ = writeln!(s, "    - {w}");
    }
    for o in &e.outcome {
        let _ = writeln!(s, "  {o}");
    }
    if !e.changes.is_empty() {
        let _ = writeln!(s, "  changed: {}", e.changes.join("; "));
    }
    s
}

/// The header in a few lines (for `dps explain` and the report).
pub fn header_text(h: &Header) -> String {
    let w = h.weights;
    let switched = if h.switched.is_empty() {
        String::new()
    } else {
        let s: Vec<String> = h.switched.iter().map(|(k, v)| format!("{k}={v}")).collect();
        format!(" with {}", s.join(", "))
    };
    let stages: Vec<String> = h
        .stages
        .iter()
        .map(|s| {
            let mut parts: Vec<String> = s.on_start.clone();
            parts.extend(s.until.iter().map(|u| format!("until {u}")));
            parts.extend(s.limit.iter().map(|n| format!("at most {n}")));
            parts.extend(s.after_each.iter().map(|a| format!("after each: {a}")));
            format!("{} ({})", s.name, parts.join("; "))
        })
        .collect();
    let adapt = if h.adapt.is_empty() {
        String::new()
    } else {
        format!(" (adapting: {})", h.adapt.join("; "))
    };
    format!(
        "trace of `{}` ({}), preset {}{switched}, weights similarity {} novelty {} object {} schema {}{adapt}, seed {}\nstages: {}",
        h.scenario,
        h.body,
        h.preset,
        w.similarity,
        w.novelty,
        w.object,
        w.schema,
        h.seed,
        stages.join(", ")
    )
}
