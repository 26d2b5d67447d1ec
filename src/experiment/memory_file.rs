//! The memory file: a saved [`Memory`] with a fingerprint of what it depends on.
//!
//! A memory is only meaningful for the body and the bootstrap schemas it was learned with: a
//! memory learned in a 10 × 10 world names cells a 5 × 5 world does not have, and its
//! bootstrap schemas replace the scenario's. So `--memory-out` writes, next to the memory's own
//! keys, a `fingerprint` key: the body spec (actions and their parameters, sensor ranges) and
//! the bootstrap schemas. `--memory-in` refuses a memory whose fingerprint differs from the
//! scenario's, saying what differs, unless the user accepts it explicitly; every memory is
//! validated (its version, and every schema's action against the body) before it is used.
//! The envelope lives here, so that the agent's own format (`agent::memory`) knows nothing of it.

use serde::{Deserialize, Serialize};

use crate::agent::Memory;
use crate::agent::config::BootstrapSchema;
use crate::agent::memory::{SplitJson, WithoutSchemas};
use crate::agent::schema::Term;
use crate::body::{ActionCall, ActionSpec, BodySpec, ParamKind, PropRange};

/// The only memory format version there is.
pub const MEMORY_VERSION: u64 = 1;

/// The top-level key the fingerprint is saved under, next to the memory's own keys.
pub const FINGERPRINT_KEY: &str = "fingerprint";

/// Memory files longer than this are refused unread (a long run's memory is tens of MB).
pub const MAX_MEMORY_BYTES: u64 = 512 * 1024 * 1024;

/// A memory of this many schemas or more is written on one line: indented, 10^5 schemas take
/// 227 MB instead of 100, and writing and reading them takes half as long again (issue 9);
/// smaller ones are indented, for reading.
pub const ONE_LINE: usize = 4096;

/// At most this many differences are listed in a mismatch diagnostic.
const MAX_DIFFERENCES: usize = 10;

/// What a memory depends on: the body it was learned with and the schemas it started from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fingerprint {
    pub actions: Vec<ActionSpec>,
    pub ranges: Vec<PropRange>,
    pub bootstrap: Vec<BootstrapSchema>,
}

impl Fingerprint {
    pub fn new(spec: &BodySpec, bootstrap: &[BootstrapSchema]) -> Fingerprint {
        let mut f = Fingerprint {
            actions: spec.actions.clone(),
            ranges: spec.ranges.clone(),
            bootstrap: bootstrap.to_vec(),
        };
        f.ranges
            .sort_by(|a, b| (&a.sensor, &a.prop).cmp(&(&b.sensor, &b.prop)));
        // Compared as saved: numbers go through the same JSON text both ways.
        serde_json::to_string(&f)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(f)
    }

    /// What differs between this (a memory's) and `scenario`'s, in words; empty when nothing.
    pub fn differences(&self, scenario: &Fingerprint) -> Vec<String> {
        let mut out = Vec::new();
        for a in &self.actions {
            match scenario.actions.iter().find(|b| b.name == a.name) {
                None => out.push(format!(
                    "the memory's body has the action `{}`, the scenario's has not",
                    a.name
                )),
                Some(b) if b != a => out.push(format!(
                    "the action `{}` is `{}` in the memory but `{}` in the scenario",
                    a.name,
                    signature(a),
                    signature(b)
                )),
                Some(_) => {}
            }
        }
        for b in &scenario.actions {
            if !self.actions.iter().any(|a| a.name == b.name) {
                out.push(format!(
                    "the scenario's body has the action `{}`, the memory's has not",
                    b.name
                ));
            }
        }
        let key = |r: &PropRange| format!("{}.{}", r.sensor, r.prop);
        for r in &self.ranges {
            match scenario.ranges.iter().find(|s| key(s) == key(r)) {
                None => out.push(format!(
                    "`{}` has a range ({} to {}) in the memory, none in the scenario",
                    key(r),
                    r.min,
                    r.max
                )),
                Some(s) if s != r => out.push(format!(
                    "`{}` ranges from {} to {} in the memory but from {} to {} in the scenario",
                    key(r),
                    r.min,
                    r.max,
                    s.min,
                    s.max
                )),
                Some(_) => {}
            }
        }
        for s in &scenario.ranges {
            if !self.ranges.iter().any(|r| key(r) == key(s)) {
                out.push(format!(
                    "`{}` has a range ({} to {}) in the scenario, none in the memory",
                    key(s),
                    s.min,
                    s.max
                ));
            }
        }
        if self.bootstrap != scenario.bootstrap {
            let only = |a: &[BootstrapSchema], b: &[BootstrapSchema]| -> Vec<String> {
                a.iter()
                    .filter(|x| !b.contains(x))
                    .map(|x| format!("`{}`", x.action))
                    .collect()
            };
            let mine = only(&self.bootstrap, &scenario.bootstrap);
            let theirs = only(&scenario.bootstrap, &self.bootstrap);
            let list = |v: &[String]| {
                let shown: Vec<&str> = v.iter().take(5).map(String::as_str).collect();
                let more = v.len().saturating_sub(5);
                if more > 0 {
                    format!("{} and {more} more", shown.join(", "))
                } else {
                    shown.join(", ")
                }
            };
            if mine.is_empty() && theirs.is_empty() {
                out.push("the bootstrap schemas are the same but in another order, or expect other outcomes".into());
            } else {
                if !mine.is_empty() {
                    out.push(format!(
                        "bootstrap schemas only in the memory: {}",
                        list(&mine)
                    ));
                }
                if !theirs.is_empty() {
                    out.push(format!(
                        "bootstrap schemas only in the scenario: {}",
                        list(&theirs)
                    ));
                }
            }
        }
        if out.len() > MAX_DIFFERENCES {
            let more = out.len() - MAX_DIFFERENCES;
            out.truncate(MAX_DIFFERENCES);
            out.push(format!("and {more} more differences"));
        }
        out
    }
}

/// `reach(x: a whole number from 0 to 4, …)`, for messages.
fn signature(a: &ActionSpec) -> String {
    let params: Vec<String> = a
        .params
        .iter()
        .map(|p| format!("{}: {}", p.name, p.kind.describe()))
        .collect();
    format!("{}({})", a.name, params.join(", "))
}

/// The memory file's text: the memory's own JSON with the fingerprint added, written straight
/// from the memory (a `serde_json::Value` of it first would hold the whole memory twice over:
/// gigabytes for 10^5 schemas, issue 9).
pub fn to_json(memory: &Memory, fingerprint: &Fingerprint) -> Result<String, serde_json::Error> {
    #[derive(Serialize)]
    struct File<'a, M> {
        #[serde(flatten)]
        memory: M,
        fingerprint: &'a Fingerprint,
    }
    if memory.schemas().len() < ONE_LINE {
        let mut text = serde_json::to_string_pretty(&File {
            memory,
            fingerprint,
        })?;
        text.push('\n');
        return Ok(text);
    }
    // One line, written around its schemas, which are written on every core: the rest (with
    // the list empty) first, then the list put in its place. The text is the one
    // `serde_json::to_string` writes.
    let rest = serde_json::to_string(&File {
        memory: WithoutSchemas(memory),
        fingerprint,
    })?;
    let empty = r#""schemas":[]"#;
    let at = rest
        .find(empty)
        .map(|i| i + empty.len() - 2)
        .ok_or_else(|| serde::ser::Error::custom("the memory's JSON has no schema list"))?;
    let schemas = memory.schemas_json()?;
    let mut text = Vec::with_capacity(rest.len() + schemas.len() + 1);
    text.extend_from_slice(&rest.as_bytes()[..at]);
    text.extend_from_slice(&schemas);
    text.extend_from_slice(&rest.as_bytes()[at + 2..]);
    text.push(b'\n');
    String::from_utf8(text).map_err(serde::ser::Error::custom)
}

/// Why a memory file's text is not a memory that can be used.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadError {
    /// Not JSON, or not the shape of a memory (where: line and column, 1-based).
    Format {
        reason: String,
        line: usize,
        column: usize,
    },
    /// A version other than [`MEMORY_VERSION`] (as written in the file).
    Version { found: String },
}

/// A memory file read: the memory and the fingerprint saved with it (`None` for a file written
/// before fingerprints were saved).
#[derive(Debug)]
pub struct Loaded {
    pub memory: Memory,
    pub fingerprint: Option<Fingerprint>,
}

/// Read a memory file's text: JSON, version 1, the fingerprint read apart from the memory.
///
/// Without a `serde_json::Value` of the text (which for 10^5 schemas took longer than reading
/// the memory and held gigabytes, issue 9): `version` and the fingerprint are read first
/// (skipping the rest), so a file of another version is refused as such whatever else it
/// holds; then the memory itself (its own reader ignores the fingerprint). A large memory is
/// split into its schemas first ([`SplitJson`]), so the first read skips only the small rest.
pub fn parse(text: &str) -> Result<Loaded, LoadError> {
    /// The keys read before the memory.
    #[derive(Deserialize)]
    struct Head {
        version: Option<serde_json::Value>,
        fingerprint: Option<serde_json::Value>,
    }
    let format = |e: serde_json::Error| LoadError::Format {
        reason: e.to_string(),
        line: e.line(),
        column: e.column(),
    };
    // (A struct is also read from a JSON array, field by field: only an object is a memory.)
    if !text.trim_start().starts_with('{') {
        return Err(match serde_json::from_str::<serde::de::IgnoredAny>(text) {
            Err(e) => format(e),
            Ok(_) => LoadError::Format {
                reason: "a memory is a JSON object".into(),
                line: 1,
                column: 1,
            },
        });
    }
    // A large memory is split first, and its version and fingerprint read from the small
    // rest (the schemas then read on every core); a small one is read in two passes.
    let split = SplitJson::of(text);
    let head: Head = match &split {
        Some(s) => serde_json::from_str(&s.rest),
        None => serde_json::from_str(text),
    }
    .map_err(format)?;
    match head.version {
        Some(v) if v.as_u64() == Some(MEMORY_VERSION) => {}
        Some(v) => {
            return Err(LoadError::Version {
                found: v.to_string(),
            });
        }
        None => {
            return Err(LoadError::Format {
                reason: "it has no `version`".into(),
                line: 1,
                column: 1,
            });
        }
    }
    let fingerprint = match head.fingerprint {
        Some(f) => Some(serde_json::from_value(f).map_err(|e| LoadError::Format {
            reason: format!("its `{FINGERPRINT_KEY}` is not one dps writes: {e}"),
            line: 1,
            column: 1,
        })?),
        None => None,
    };
    let memory = match split.and_then(SplitJson::read) {
        Some(m) => m,
        None => serde_json::from_str(text).map_err(format)?,
    };
    Ok(Loaded {
        memory,
        fingerprint,
    })
}

/// Every schema's action must be one `spec` has, with the right number of arguments, each
/// constant argument of the parameter's kind and in its range; `Err` says which does not.
pub fn validate(memory: &Memory, spec: &BodySpec) -> Result<(), String> {
    for (i, s) in memory.schemas().iter().enumerate() {
        let invalid = |why: String| format!("schema {i} (`{}`): {why}", s.action.name);
        let Some(action) = spec.action(&s.action.name) else {
            return Err(invalid("the body has no such action".into()));
        };
        if action.params.len() != s.action.args.len() {
            return Err(invalid(format!(
                "it has {} arguments, the action takes {}",
                s.action.args.len(),
                action.params.len()
            )));
        }
        for (t, p) in s.action.args.iter().zip(&action.params) {
            if let Term::Val(v) = t {
                let one = BodySpec {
                    actions: vec![ActionSpec {
                        name: action.name.clone(),
                        params: vec![p.clone()],
                    }],
                    ranges: Vec::new(),
                };
                let call = ActionCall {
                    name: action.name.clone(),
                    args: vec![v.clone()],
                };
                crate::world::check_call(&one, &call).map_err(|e| invalid(e.message))?;
            } else if !matches!(p.kind, ParamKind::Int { .. } | ParamKind::Float { .. })
                && matches!(t, Term::Var { offset, .. } if *offset != 0)
            {
                return Err(invalid(format!(
                    "`{}` is not a number, so it cannot be offset",
                    p.name
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::ParamSpec;

    fn spec(max: i64) -> BodySpec {
        BodySpec {
            actions: vec![
                ActionSpec {
                    name: "reach".into(),
                    params: vec![ParamSpec {
                        name: "x".into(),
                        kind: ParamKind::Int { min: 0, max },
                    }],
                },
                ActionSpec {
                    name: "grasp".into(),
                    params: vec![],
                },
            ],
            ranges: vec![PropRange {
                sensor: "touch".into(),
                prop: "x".into(),
                min: 0.0,
                max: max as f64,
            }],
        }
    }

    #[test]
    fn differences_name_each_action_and_range_that_differs() {
        let saved = Fingerprint::new(&spec(9), &[]);
        let mut small = spec(4);
        small.actions.pop();
        let ours = Fingerprint::new(&small, &[]);
        assert_eq!(saved.differences(&saved.clone()), Vec::<String>::new());
        assert_eq!(
            saved.differences(&ours),
            vec![
                "the action `reach` is `reach(x: a whole number from 0 to 9)` in the memory but \
                 `reach(x: a whole number from 0 to 4)` in the scenario"
                    .to_string(),
                "the memory's body has the action `grasp`, the scenario's has not".to_string(),
                "`touch.x` ranges from 0 to 9 in the memory but from 0 to 4 in the scenario"
                    .to_string(),
            ]
        );
    }

    #[test]
    fn only_version_1_is_read() {
        let body = r#""time": 0, "location_props": [], "schemas": [], "chains": [], "stats": []"#;
        let v2 = format!("{{\"version\": 2, {body}}}");
        assert_eq!(
            parse(&v2).unwrap_err(),
            LoadError::Version { found: "2".into() }
        );
        let text = format!("{{\"version\": \"1\", {body}}}");
        assert_eq!(
            parse(&text).unwrap_err(),
            LoadError::Version {
                found: "\"1\"".into()
            }
        );
        let ok = parse(&format!("{{\"version\": 1, {body}}}")).unwrap();
        assert!(ok.fingerprint.is_none());
    }

    #[test]
    fn a_memory_of_the_wrong_shape_is_located() {
        let text = "{\"version\": 1,\n\"location_props\": [], \"schemas\": [], \"chains\": [], \"stats\": [],\n\"time\": \"soon\"}";
        match parse(text).unwrap_err() {
            LoadError::Format { line, reason, .. } => {
                assert_eq!(line, 3, "{reason}");
                assert!(reason.contains("soon"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_fingerprint_round_trips_beside_the_memory() {
        let body = r#"{"version": 1, "time": 3, "location_props": [], "schemas": [], "chains": [], "stats": []}"#;
        let m = parse(body).unwrap().memory;
        let f = Fingerprint::new(&spec(4), &[]);
        let text = to_json(&m, &f).unwrap();
        let back = parse(&text).unwrap();
        assert_eq!(back.fingerprint, Some(f));
        assert_eq!(back.memory.time(), 3);
    }

    /// A version other than 1 is refused as such even when the rest is of another shape
    /// (the version is read before the memory), and a JSON value that is not an object is
    /// said to be one.
    #[test]
    fn the_version_is_read_before_the_memory_and_a_memory_is_an_object() {
        let v2 = r#"{"schemas": {"a new": "shape"}, "version": 2}"#;
        assert_eq!(
            parse(v2).unwrap_err(),
            LoadError::Version { found: "2".into() }
        );
        for text in ["[1, 2]", "  3", "\"memory\""] {
            match parse(text).unwrap_err() {
                LoadError::Format { reason, .. } => {
                    assert_eq!(reason, "a memory is a JSON object", "{text}")
                }
                other => panic!("{text}: {other:?}"),
            }
        }
        match parse("{\"version\": 1,\n\"time\": ").unwrap_err() {
            LoadError::Format { line, .. } => assert_eq!(line, 2),
            other => panic!("{other:?}"),
        }
    }

    /// Written straight from the memory, the file holds exactly the JSON a `serde_json::Value`
    /// of the memory with the fingerprint inserted held (as dps wrote it before), keys in the
    /// memory's own order, and reads back to the same memory.
    #[test]
    fn the_file_is_the_memory_and_its_fingerprint() {
        let body = r#"{"version": 1, "time": 3, "location_props": ["x"], "schemas": [{"id": 0, "action": {"name": "grasp", "args": []}, "pre": [], "post": [{"sensor": "touch", "body": false, "props": {"x": 1}}], "activations": 2, "successes": 1, "last_run": 3}], "chains": [], "stats": []}"#;
        let m = parse(body).unwrap().memory;
        let f = Fingerprint::new(&spec(4), &[]);
        let text = to_json(&m, &f).unwrap();
        let mut old = serde_json::to_value(&m).unwrap();
        old.as_object_mut()
            .unwrap()
            .insert(FINGERPRINT_KEY.into(), serde_json::to_value(&f).unwrap());
        let new: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(new, old);
        assert!(text.starts_with("{\n  \"version\": 1,"), "{text}");
        assert!(text.ends_with("}\n"));
        let back = parse(&text).unwrap();
        assert_eq!(
            serde_json::to_value(&back.memory).unwrap(),
            serde_json::to_value(&m).unwrap()
        );
    }

    /// A memory of [`ONE_LINE`] schemas or more is written on one line (read on every core
    /// when it is read back, to the same memory); a smaller one indented.
    #[test]
    fn a_large_memory_is_one_line_and_reads_back_the_same() {
        let schema = |i: usize| {
            format!(
                r#"{{"id": {i}, "action": {{"name": "reach", "args": [{x}, 0]}}, "pre": [{{"sensor": "visual", "props": {{"colour": "red", "x": {x}}}}}], "post": [{{"sensor": "hand", "body": true, "props": {{"x": {x}}}}}], "activations": 1, "successes": 1, "last_run": 2}}"#,
                x = i % 97
            )
        };
        let memory = |n: usize| {
            let schemas: Vec<String> = (0..n).map(schema).collect();
            let text = format!(
                r#"{{"version": 1, "time": 3, "location_props": ["x"], "schemas": [{}], "chains": [{{"id": 0, "members": [0, 1], "activations": 1, "successes": 1, "last_run": 2, "motor": false}}], "stats": []}}"#,
                schemas.join(", ")
            );
            parse(&text).unwrap().memory
        };
        let f = Fingerprint::new(&spec(4), &[]);
        let large = memory(ONE_LINE);
        let text = to_json(&large, &f).unwrap();
        assert_eq!(text.lines().count(), 1);
        // Written around its schemas on every core, the text is the one serde_json writes.
        #[derive(Serialize)]
        struct Serial<'a> {
            #[serde(flatten)]
            memory: &'a Memory,
            fingerprint: &'a Fingerprint,
        }
        let serial = serde_json::to_string(&Serial {
            memory: &large,
            fingerprint: &f,
        })
        .unwrap();
        assert_eq!(text, serial + "\n");
        assert!(text.contains(r#""chains":[{"id":0,"members":[0,1]"#));
        let back = parse(&text).unwrap();
        assert_eq!(back.fingerprint, Some(f.clone()));
        assert_eq!(
            serde_json::to_string(&back.memory).unwrap(),
            serde_json::to_string(&large).unwrap()
        );
        assert!(to_json(&memory(3), &f).unwrap().lines().count() > 10);
    }
}
