//! Golden tests: every diagnostic code has a failing input in tests/ui/, rendered without colour
//! at 80 columns, so that the wording of each is reviewed in its snapshot.
//!
//! A first line `// do: a; b` runs those actions on the world after the file checks (for the
//! diagnostics of `dps simulate` and of the world at run time; a blocked action shows its
//! `dps::world::blocked` note).

use std::path::Path;

use dps::body::Body;
use dps::cli::{ErrorFormat, render};
use dps::model::load;
use dps::world::{Outcome, World, parse_action};

fn run(path: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let rel = path.strip_prefix(root).unwrap_or(path);
    let text = std::fs::read(path).unwrap_or_default();
    let actions: Option<Vec<String>> = String::from_utf8_lossy(&text)
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("// do:"))
        .map(|a| a.split(';').map(|s| s.trim().to_string()).collect());
    let mut out = String::new();
    match load(rel) {
        Err(d) => {
            for p in &d.problems {
                out.push_str(&render(p, ErrorFormat::Plain, false, 80));
            }
        }
        Ok(s) => {
            let mut w = World::new(&s, 0);
            for a in actions.unwrap_or_default() {
                let call = match parse_action(w.spec(), &a) {
                    Ok(c) => c,
                    Err(p) => {
                        out.push_str(&render(&p, ErrorFormat::Plain, false, 80));
                        break;
                    }
                };
                match w.perform(&call) {
                    Err(e) => {
                        out.push_str(&render(&*e, ErrorFormat::Plain, false, 80));
                        break;
                    }
                    // Not an error: what `dps simulate` and the trace say of the action.
                    Ok(Outcome::Blocked(p)) => {
                        out.push_str(&render(&*p, ErrorFormat::Plain, false, 80));
                        break;
                    }
                    Ok(Outcome::Done) => {}
                }
            }
        }
    }
    out
}

#[test]
fn every_failing_input_renders_its_diagnostics() {
    insta::glob!("ui/*.dps", |path| {
        let out = run(path);
        assert!(!out.is_empty(), "{} gave no diagnostic", path.display());
        // The file is named after the code it shows: `check_weights_sum` → `dps::check::weights_sum`.
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default();
        let (phase, rest) = stem.split_once('_').unwrap_or((stem, ""));
        let phase = if phase == "parse"
            || phase == "load"
            || phase == "check"
            || phase == "world"
            || phase == "simulate"
        {
            phase
        } else {
            "?"
        };
        // `parse_syntax__eof`: a second input for the same code.
        let rest = rest.split("__").next().unwrap_or_default();
        let code = format!("dps::{phase}::{rest}");
        assert!(
            out.contains(&code),
            "{} does not show `{code}`:\n{out}",
            path.display()
        );
        insta::assert_snapshot!(out);
    });
}
