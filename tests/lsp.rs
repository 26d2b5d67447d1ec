//! `dps lsp` as an editor talks to it: JSON-RPC with Content-Length framing over the child's
//! stdin/stdout, every wait bounded so that a hang fails the test instead of blocking it.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use serde_json::{Value, json};

const TIMEOUT: Duration = Duration::from_secs(30);

/// The world the editor opens: one typo (`gripp`) after non-ASCII text on its line.
const WORLD: &str = "use std::grid
use std::senses

// Whether a box has a lid.
property lid: bool = false

grid 5 x 5
body hand { at: (0, 0) }
object cube { colour: red, shape: cube, at: (1, 3), lid: true }

rule squeeze: on grasp when body b => set b.grip = 1.0
rule typo: on grasp /* é𝄞 */ when body b => set b.gripp = 1.0

agent {
  bootstrap reach(x, y) for cell(x, y) expect proprioception { x: x, y: y }
  bootstrap grasp
}
";

/// The labels of a completion answer.
fn labels_of(items: &Value) -> Vec<String> {
    items
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap().to_string())
        .collect()
}

struct Client {
    child: Child,
    stdin: ChildStdin,
    inbox: Receiver<Value>,
    next_id: i64,
}

impl Drop for Client {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Read one framed message (None at the end of the stream).
fn read_message(r: &mut impl BufRead) -> Option<Value> {
    let mut length = None;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(v) = line.strip_prefix("Content-Length: ") {
            length = v.parse::<usize>().ok();
        }
    }
    let mut body = vec![0; length?];
    r.read_exact(&mut body).ok()?;
    serde_json::from_slice(&body).ok()
}

impl Client {
    fn start(cache: &std::path::Path) -> Client {
        let mut child = Command::new(env!("CARGO_BIN_EXE_dps"))
            .arg("lsp")
            .env("XDG_CACHE_HOME", cache)
            // Not the documents' folder: imports must resolve from each document's path.
            .current_dir(cache)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let stdin = child.stdin.take().unwrap();
        let stdout = child.stdout.take().unwrap();
        let (tx, inbox) = channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(stdout);
            while let Some(m) = read_message(&mut r) {
                if tx.send(m).is_err() {
                    break;
                }
            }
        });
        Client {
            child,
            stdin,
            inbox,
            next_id: 1,
        }
    }

    fn send(&mut self, msg: Value) {
        let body = msg.to_string();
        write!(self.stdin, "Content-Length: {}\r\n\r\n{body}", body.len()).unwrap();
        self.stdin.flush().unwrap();
    }

    fn notify(&mut self, method: &str, params: Value) {
        self.send(json!({"jsonrpc": "2.0", "method": method, "params": params}));
    }

    /// Send a request and wait for its response (notifications in between are skipped).
    fn request(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        self.send(json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        loop {
            let m = self.wait(&format!("the response to `{method}`"));
            if m["id"] == json!(id) {
                assert!(m.get("error").is_none(), "{method} failed: {m}");
                return m["result"].clone();
            }
        }
    }

    fn wait(&mut self, what: &str) -> Value {
        match self.inbox.recv_timeout(TIMEOUT) {
            Ok(m) => m,
            Err(e) => panic!("no {what} within {TIMEOUT:?} ({e})"),
        }
    }

    fn diagnostics(&mut self) -> Value {
        loop {
            let m = self.wait("publishDiagnostics");
            if m["method"] == "textDocument/publishDiagnostics" {
                return m["params"].clone();
            }
        }
    }
}

fn at(line: u32, character: u32, uri: &str) -> Value {
    json!({"textDocument": {"uri": uri}, "position": {"line": line, "character": character}})
}

#[test]
fn an_editor_session_from_initialize_to_exit() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let file = dir.path().join("world.dps");
    std::fs::write(&file, WORLD).unwrap();
    let uri = format!("file://{}", file.display());
    let mut c = Client::start(cache.path());

    let init = c.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    let caps = &init["capabilities"];
    assert_eq!(caps["hoverProvider"], true);
    assert_eq!(caps["definitionProvider"], true);
    assert_eq!(caps["documentFormattingProvider"], true);
    assert_eq!(caps["textDocumentSync"], 1, "full sync");
    c.notify("initialized", json!({}));

    // The typo: line 12 (0-based 11); before `gripp` the line has 50 characters, and `𝄞`
    // counts 2 UTF-16 units: columns 51..56.
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "dps", "version": 1, "text": WORLD}}),
    );
    let d = c.diagnostics();
    assert_eq!(d["uri"], uri.as_str());
    let list = d["diagnostics"].as_array().unwrap();
    assert_eq!(list.len(), 1, "{d}");
    assert_eq!(list[0]["code"], "dps::check::unknown_property");
    assert_eq!(
        list[0]["range"],
        json!({"start": {"line": 11, "character": 51}, "end": {"line": 11, "character": 56}})
    );
    let message = list[0]["message"].as_str().unwrap();
    assert!(
        message.contains("unknown property `gripp`") && message.contains("did you mean `grip`?")
    );

    // Hover on `grip` (line 10 `set b.grip`): its type, default and stdlib doc comment.
    let line10 = WORLD.lines().nth(10).unwrap();
    let grip = line10.find("b.grip").unwrap() as u32 + 3;
    let h = c.request("textDocument/hover", at(10, grip, &uri));
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(text.contains("property grip: float 0..1 = 0.0"), "{text}");
    assert!(text.contains("Type `float 0..1`, default `0.0`."), "{text}");
    assert!(
        text.contains("The hand's grip: 0 open, 1 fully closed."),
        "{text}"
    );
    assert!(text.contains("`std::entities`"), "{text}");
    // Hover on the action `reach` of the bootstrap: its parameters.
    let h = c.request("textDocument/hover", at(14, 13, &uri));
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(
        text.contains("Parameters: `x: column`, `y: row`."),
        "{text}"
    );
    // Hover on the document's own property: its doc comment.
    let h = c.request("textDocument/hover", at(8, 54, &uri));
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(
        text.contains("Type `bool`, default `false`.") && text.contains("Whether a box has a lid."),
        "{text}"
    );

    // Definition of `lid` (in `lid: true`): the property, line 5 (0-based 4), `lid` at 9..12.
    let loc = c.request("textDocument/definition", at(8, 53, &uri));
    assert_eq!(loc["uri"], uri.as_str());
    assert_eq!(
        loc["range"],
        json!({"start": {"line": 4, "character": 9}, "end": {"line": 4, "character": 12}})
    );
    // Definition of `grasp` (line 10 `on grasp`): in std::grid, materialised in the cache.
    let loc = c.request("textDocument/definition", at(10, 18, &uri));
    let target = loc["uri"].as_str().unwrap();
    assert!(target.ends_with("/dps/stdlib-0.1.0/grid.dps"), "{target}");
    let path = target.strip_prefix("file://").unwrap();
    let grid = std::fs::read_to_string(path).unwrap();
    assert_eq!(grid, dps::model::stdlib::module("grid").unwrap());
    let line = grid.lines().position(|l| l == "action grasp").unwrap();
    assert_eq!(
        loc["range"],
        json!({"start": {"line": line, "character": 7}, "end": {"line": line, "character": 12}})
    );
    // Definition of the sensor `proprioception` (line 14, after `expect `): std::senses.
    let line14 = WORLD.lines().nth(14).unwrap();
    let sensor = line14.find("proprioception").unwrap() as u32 + 1;
    let loc = c.request("textDocument/definition", at(14, sensor, &uri));
    let target = loc["uri"].as_str().unwrap();
    assert!(target.ends_with("/senses.dps"), "{target}");
    let senses = std::fs::read_to_string(target.strip_prefix("file://").unwrap()).unwrap();
    let line = senses
        .lines()
        .position(|l| l.starts_with("sensor proprioception "))
        .unwrap();
    assert_eq!(
        loc["range"],
        json!({"start": {"line": line, "character": 7}, "end": {"line": line, "character": 21}})
    );
    // Definition of the module `std::senses`: the top of its file.
    let loc = c.request("textDocument/definition", at(1, 7, &uri));
    assert!(loc["uri"].as_str().unwrap().ends_with("/senses.dps"));
    assert_eq!(loc["range"]["start"], json!({"line": 0, "character": 0}));

    // Completion: after `b.` only properties; elsewhere entities, actions, sensors, keywords.
    let dot = line10.find("b.grip").unwrap() as u32 + 2;
    let items = c.request("textDocument/completion", at(10, dot, &uri));
    let labels = labels_of(&items);
    assert!(
        labels.iter().any(|l| l == "grip")
            && labels.iter().any(|l| l == "lid")
            && labels.iter().any(|l| l == "colour")
    );
    assert!(
        !labels.iter().any(|l| l == "reach") && !labels.iter().any(|l| l == "cube"),
        "{labels:?}"
    );
    let items = c.request("textDocument/completion", at(16, 12, &uri));
    let labels = labels_of(&items);
    for want in [
        "cube",
        "hand",
        "reach",
        "release",
        "proprioception",
        "visual",
        "lid",
        "bootstrap",
    ] {
        assert!(
            labels.iter().any(|l| l == want),
            "{want} missing from {labels:?}"
        );
    }

    // Fixing the typo clears the diagnostics.
    let fixed = WORLD.replace("gripp", "grip");
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": fixed}]}),
    );
    let d = c.diagnostics();
    assert_eq!(d["diagnostics"], json!([]), "{d}");

    // Formatting: one edit of the whole text to `dps fmt`'s layout.
    let messy = fixed.replace("body hand { at: (0, 0) }", "body hand{at:(0,0)}");
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 3}, "contentChanges": [{"text": messy}]}),
    );
    c.diagnostics();
    let edits = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": true}}),
    );
    let edits = edits.as_array().unwrap();
    assert_eq!(edits.len(), 1);
    assert_eq!(
        edits[0]["newText"],
        dps::fmt::format("w", &messy).unwrap().as_str()
    );
    assert_eq!(
        edits[0]["newText"].as_str().unwrap(),
        fixed,
        "the fixed file is canonical"
    );
    assert_eq!(
        edits[0]["range"]["start"],
        json!({"line": 0, "character": 0})
    );
    assert_eq!(
        edits[0]["range"]["end"],
        json!({"line": 17, "character": 0})
    );

    // Shutdown, then exit: the server ends with 0.
    assert_eq!(c.request("shutdown", json!(null)), json!(null));
    c.notify("exit", json!(null));
    let deadline = std::time::Instant::now() + TIMEOUT;
    loop {
        if let Some(status) = c.child.try_wait().unwrap() {
            assert_eq!(status.code(), Some(0));
            break;
        }
        assert!(std::time::Instant::now() < deadline, "dps lsp did not exit");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_document_that_does_not_parse_still_gets_a_diagnostic_and_unknown_requests_an_error() {
    let cache = tempfile::tempdir().unwrap();
    let mut c = Client::start(cache.path());
    c.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    c.notify("initialized", json!({}));
    let uri = "untitled:Untitled-1";
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "dps", "version": 1, "text": "grid 5 x\n"}}),
    );
    let d = c.diagnostics();
    let list = d["diagnostics"].as_array().unwrap();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0]["code"], "dps::parse::syntax");
    // At the end of the text: the span is the final line break (bytes 8..9).
    assert_eq!(
        list[0]["range"],
        json!({"start": {"line": 0, "character": 8}, "end": {"line": 1, "character": 0}})
    );
    // Hover where nothing is indexed: null, not an error; formatting a broken file: null.
    assert_eq!(c.request("textDocument/hover", at(0, 1, uri)), json!(null));
    assert_eq!(
        c.request(
            "textDocument/formatting",
            json!({"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": true}})
        ),
        json!(null)
    );
    c.send(json!({"jsonrpc": "2.0", "id": 99, "method": "textDocument/rename", "params": {}}));
    loop {
        let m = c.wait("the error for an unknown method");
        if m["id"] == 99 {
            assert_eq!(m["error"]["code"], -32601);
            break;
        }
    }
    c.request("shutdown", json!(null));
    c.notify("exit", json!(null));
}

#[test]
fn the_vscode_extension_starts_dps_lsp_for_dps_files() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("editors/vscode");
    let pkg: Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("package.json")).unwrap()).unwrap();
    assert_eq!(pkg["main"], "./extension.js");
    assert!(
        pkg["activationEvents"]
            .as_array()
            .unwrap()
            .contains(&json!("onLanguage:dps"))
    );
    assert_eq!(
        pkg["contributes"]["configuration"]["properties"]["dps.path"]["default"],
        "dps"
    );
    assert!(pkg["dependencies"]["vscode-languageclient"].is_string());
    let js = std::fs::read_to_string(root.join("extension.js")).unwrap();
    assert!(js.contains("args: ['lsp']") && js.contains("language: 'dps'"));
}

#[test]
fn relative_imports_resolve_from_the_documents_folder() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("lib")).unwrap();
    let walls = dir.path().join("lib/walls.dps");
    std::fs::write(
        &walls,
        "// Walls block the hand.\nproperty wall: bool = false\n",
    )
    .unwrap();
    let world = dir.path().join("world.dps");
    let text = "use std::grid\nuse \"lib/walls.dps\"\ngrid 5 x 5\nbody hand { at: (0, 0) }\nobject w { colour: grey, shape: wall, at: (1, 1), wall: true }\n";
    std::fs::write(&world, text).unwrap();
    let uri = format!("file://{}", world.display());
    let mut c = Client::start(cache.path());
    c.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    c.notify("initialized", json!({}));
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "dps", "version": 1, "text": text}}),
    );
    let d = c.diagnostics();
    assert_eq!(d["diagnostics"], json!([]), "{d}");
    // `wall` (line 4 `wall: true`) is defined in lib/walls.dps, line 2.
    let loc = c.request("textDocument/definition", at(4, 51, &uri));
    assert_eq!(loc["uri"], format!("file://{}", walls.display()).as_str());
    assert_eq!(
        loc["range"],
        json!({"start": {"line": 1, "character": 9}, "end": {"line": 1, "character": 13}})
    );
    let h = c.request("textDocument/hover", at(4, 51, &uri));
    assert!(
        h["contents"]["value"]
            .as_str()
            .unwrap()
            .contains("Walls block the hand.")
    );

    // A problem inside the imported file is shown on its `use` (line 2, 0-based 1).
    std::fs::write(&walls, "property wall: bool = 3\n").unwrap();
    c.notify(
        "textDocument/didSave",
        json!({"textDocument": {"uri": uri}}),
    );
    let d = c.diagnostics();
    let list = d["diagnostics"].as_array().unwrap();
    assert_eq!(list.len(), 1, "{d}");
    assert!(
        list[0]["message"]
            .as_str()
            .unwrap()
            .contains("walls.dps`: "),
        "{d}"
    );
    assert_eq!(
        list[0]["range"],
        json!({"start": {"line": 1, "character": 0}, "end": {"line": 1, "character": 19}})
    );
    c.request("shutdown", json!(null));
    c.notify("exit", json!(null));
}
