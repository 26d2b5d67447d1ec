//! The loader never panics, whatever the text: random text, and random edits of the shipped
//! scenarios (the inputs closest to real mistakes).

use proptest::prelude::*;

const SCENARIO: &str = include_str!("../scenarios/experiment-2-icub.dps");
const TOKENS: &[&str] = &[
    "(",
    ")",
    "{",
    "}",
    "[",
    "]",
    ",",
    ";",
    ":",
    "=>",
    "==",
    ".",
    "..",
    "-",
    "*",
    "/",
    "\"",
    "/*",
    "//",
    "\n",
    "object",
    "body",
    "top",
    "at",
    "no",
    "where",
    "rule",
    "on",
    "when",
    "set",
    "remove",
    "emit",
    "use",
    "std::grid",
    "sensor",
    "for",
    "action",
    "agent",
    "bootstrap",
    "cell",
    "experiment",
    "stage",
    "until",
    "gone",
    "reset",
    "hardware",
    "x",
    "o",
    "1",
    "0.5",
    "99999999999999999999",
    "1e999",
    "é",
    "→",
    "\u{a0}",
    "top→",
    "→object",
    "\u{0}",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, .. ProptestConfig::default() })]

    #[test]
    fn random_token_soup_never_panics(toks in prop::collection::vec(0..TOKENS.len(), 0..60)) {
        let text: String = toks.iter().map(|i| TOKENS[*i]).collect::<Vec<_>>().join(" ");
        let _ = dps::model::load_str("soup.dps", &text);
    }

    #[test]
    fn edited_scenarios_never_panic(at in 0..SCENARIO.len(), cut in 0..40usize, tok in 0..TOKENS.len()) {
        let mut at = at;
        while !SCENARIO.is_char_boundary(at) { at -= 1; }
        let mut end = (at + cut).min(SCENARIO.len());
        while !SCENARIO.is_char_boundary(end) { end -= 1; }
        let text = format!("{}{}{}", &SCENARIO[..at], TOKENS[tok], &SCENARIO[end..]);
        if let Err(d) = dps::model::load_str("edited.dps", &text) {
            // Every problem renders.
            for p in &d.problems {
                let _ = dps::cli::render(p, dps::cli::ErrorFormat::Plain, false, 80);
                let _ = dps::cli::render(p, dps::cli::ErrorFormat::Json, false, 80);
            }
            prop_assert!(!d.is_empty());
        }
    }

    #[test]
    fn any_string_never_panics(s in "\\PC{0,200}") {
        let _ = dps::model::load_str("any.dps", &s);
    }

    #[test]
    fn any_command_template_never_panics(t in "[a-z0-9 (){}\\[\\]+*/.\u{a0}é\u{2003}\\-]{0,60}") {
        let src = format!(
            "action reach(x: column, y: row)\nhardware h {{ port commands \"/h\" success \"[ack]\" perceive read \"/s\" action reach sends \"{}\" }}",
            t.replace('"', "")
        );
        let _ = dps::model::load_str("template.dps", &src);
    }
}
