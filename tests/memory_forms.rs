//! Memories written by older dps still load (issue 9: the load was sped up, the saved form
//! kept), a load and save round trip is exact, and malformed memory files are diagnostics,
//! never panics.

use dps::agent::Memory;
use dps::experiment::memory_file;

/// A memory in the oldest form dps wrote: no `focus`, `effects`, `generalised`, `bootstrap`,
/// `sources` on schemas, no `failed_at` on chains, no `last_in_schemas`/`recent` in the
/// statistics, no `successions`, `bound_runs`, `programs` or `weights`. Schema 0 (reach the
/// cube) leads to schema 1 (grasp it); chain 0 is the two.
const OLD_FORM: &str = r#"{
  "version": 1,
  "time": 7,
  "location_props": ["x", "y"],
  "schemas": [
    {"id": 0, "action": {"name": "reach", "args": [2, 2]},
     "pre": [{"sensor": "visual", "props": {"colour": "red", "x": 2, "y": 2}}],
     "post": [{"sensor": "visual", "props": {"colour": "red", "x": 2, "y": 2}},
              {"sensor": "proprioception", "body": true, "props": {"grip": 0.0, "x": 2, "y": 2}}],
     "activations": 3, "successes": 2, "last_run": 5},
    {"id": 1, "action": {"name": "grasp"},
     "pre": [{"sensor": "visual", "props": {"colour": "red", "x": 2, "y": 2}},
             {"sensor": "proprioception", "body": true, "props": {"grip": 0.0, "x": 2, "y": 2}}],
     "post": [{"sensor": "visual", "props": {"colour": "red", "x": 2, "y": 2}},
              {"sensor": "proprioception", "body": true, "props": {"grip": 1.0, "x": 2, "y": 2}}],
     "activations": 1, "successes": 1, "last_run": 6}
  ],
  "chains": [{"id": 0, "members": [0, 1], "activations": 1, "successes": 1, "last_run": 6,
              "motor": false}],
  "stats": [[{"Feature": {"sensor": "visual", "prop": "colour", "value": "red"}},
             {"perceived": 7, "in_schemas": 2, "hab_n": 1, "hab_sum": 5}]]
}"#;

#[test]
fn an_old_form_memory_loads_with_its_links() {
    let m: Memory = serde_json::from_str(OLD_FORM).expect("an old memory loads");
    assert_eq!(m.schemas().len(), 2);
    assert_eq!(m.time(), 7);
    assert_eq!(m.chains().len(), 1);
    assert!(
        m.schemas()
            .iter()
            .all(|s| s.focus.is_empty() && !s.bootstrap)
    );
    // The links are rebuilt on load (the graph is not saved): reach → grasp, and grasp →
    // reach (the cube is still there, and reaching would open the hand).
    let spec = dps::body::BodySpec::default();
    let mut config = dps::agent::config::AgentConfig::default();
    config.set_excitation(dps::agent::config::ExcitationModel::Paper);
    let agent = dps::agent::Agent::with_memory(config, spec, m.clone());
    let mut edges: Vec<(String, String)> = agent
        .graph()
        .edges
        .into_iter()
        .map(|e| (e.from, e.to))
        .collect();
    edges.sort();
    let want = [("s0", "s1"), ("s1", "s0")].map(|(a, b)| (a.to_string(), b.to_string()));
    assert_eq!(edges, want);
    // Saved and loaded again: the same memory, and the same text a second time.
    let text = serde_json::to_string(&m).expect("saves");
    let again: Memory = serde_json::from_str(&text).expect("loads back");
    assert_eq!(again.schemas(), m.schemas());
    assert_eq!(serde_json::to_string(&again).expect("saves"), text);
    // Through the memory file reader `--memory-in` uses, too.
    let loaded = memory_file::parse(OLD_FORM).expect("the file reader takes it");
    assert!(loaded.fingerprint.is_none());
    assert_eq!(loaded.memory.schemas(), m.schemas());
}

#[test]
fn a_memory_written_by_the_last_release_form_loads() {
    // The form `--memory-out` writes today (fbb48a9's code, Experiment 1b, `authors`),
    // fingerprint included: the optional fields are present.
    let text = r#"{"chains": [], "fingerprint": {"actions": [{"name": "press", "params": []}],
      "bootstrap": [{"action": {"args": [], "name": "press"}, "post": []}], "ranges": []},
      "location_props": [], "schemas": [
        {"action": {"args": [], "name": "press"}, "activations": 1, "bootstrap": true,
         "focus": [], "generalised": false, "id": 0, "last_run": 1, "post": [], "pre": [],
         "sources": [], "successes": 1},
        {"action": {"args": [], "name": "press"}, "activations": 9, "bootstrap": false,
         "effects": [{"body": false, "props": {"colour": "red", "shape": "cube"}, "sensor": "press"}],
         "focus": [{"body": false, "props": {"colour": "red", "shape": "cube", "x": 2, "y": 2}, "sensor": "visual"}],
         "generalised": false, "id": 1, "last_run": 10,
         "post": [{"body": false, "props": {"colour": "red", "shape": "cube", "x": 2, "y": 2}, "sensor": "visual"},
                  {"body": true, "props": {"grip": 0.0, "x": 2, "y": 2}, "sensor": "proprioception"}],
         "pre": [{"body": false, "props": {"colour": "red", "shape": "cube", "x": 2, "y": 2}, "sensor": "visual"}],
         "sources": [], "successes": 9}],
      "stats": [[{"Object": {"props": [["colour", "red"], ["shape", "cube"]], "sensor": "press"}},
                 {"hab_n": 0, "hab_sum": 0, "in_schemas": 9, "last_in_schemas": 0, "perceived": 0,
                  "recent": [8, 9, 10]}]],
      "time": 10, "version": 1}"#;
    let loaded = memory_file::parse(text).expect("loads");
    assert!(loaded.fingerprint.is_some());
    assert_eq!(loaded.memory.schemas().len(), 2);
    assert_eq!(loaded.memory.schemas()[1].effects.len(), 1);
}

#[test]
fn malformed_memories_are_errors_not_panics() {
    let bad = [
        // Not JSON, or cut short.
        "{",
        &OLD_FORM[..OLD_FORM.len() / 2],
        // Props as a list, a pattern without a sensor, a variable without an offset.
        r#"{"version": 1, "time": 0, "location_props": [], "chains": [], "stats": [],
            "schemas": [{"id": 0, "action": {"name": "a"}, "pre": [{"sensor": "v", "props": []}],
            "post": [], "activations": 0, "successes": 0, "last_run": 0}]}"#,
        r#"{"version": 1, "time": 0, "location_props": [], "chains": [], "stats": [],
            "schemas": [{"id": 0, "action": {"name": "a"}, "pre": [{"props": {}}],
            "post": [], "activations": 0, "successes": 0, "last_run": 0}]}"#,
        r#"{"version": 1, "time": 0, "location_props": [], "chains": [], "stats": [],
            "schemas": [{"id": 0, "action": {"name": "a"}, "pre": [{"sensor": "v",
            "props": {"x": {"var": "x"}}}], "post": [], "activations": 0, "successes": 0,
            "last_run": 0}]}"#,
        // A property value that is neither a value nor a variable.
        r#"{"version": 1, "time": 0, "location_props": [], "chains": [], "stats": [],
            "schemas": [{"id": 0, "action": {"name": "a"}, "pre": [{"sensor": "v",
            "props": {"x": [1, 2]}}], "post": [], "activations": 0, "successes": 0,
            "last_run": 0}]}"#,
        // Another version.
        r#"{"version": 2, "time": 0}"#,
    ];
    for text in bad {
        assert!(
            memory_file::parse(text).is_err(),
            "accepted a malformed memory: {text}"
        );
    }
    // Chains and successions naming schemas that are not stored are dropped, not trusted.
    let dangling = r#"{"version": 1, "time": 0, "location_props": [], "stats": [],
        "schemas": [], "chains": [{"id": 0, "members": [3, 4], "activations": 0,
        "successes": 0, "last_run": 0, "motor": false}], "successions": [[0, 9]]}"#;
    let m = memory_file::parse(dangling).expect("loads without the dangling parts");
    assert!(m.memory.chains().is_empty());
}
