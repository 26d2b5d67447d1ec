//! `dps fmt`: one canonical layout for `.dps` files, comments kept where they were.
//!
//! The formatter changes whitespace only: the tokens (and comments) come out in the order and
//! with the text they had, so the formatted file means exactly what the original meant. What it
//! decides:
//!
//! - spacing within a line: one space between tokens, none before `,` `;` `:` `)` `%`, none
//!   after `(`, none around `.` `..` `::`, none between a name and its `(` or after a unary
//!   `-`; two words written together (`120s`) stay together;
//! - line breaks: each top-level item starts a line; the items of `agent`, `experiment` and
//!   `hardware` blocks take a line each; a bracket whose contents span lines opens and closes
//!   on lines of its own; other line breaks are the author's, blank lines kept (at most one,
//!   none at the start or end of a block or the file);
//! - indentation: two spaces per open bracket, two more for a line that continues an item
//!   (`when …`, `=> …`) rather than starting one; a comment on a line of its own takes the
//!   indentation of what follows it; trailing whitespace goes.
//!
//! It does not wrap long lines. Rules of the grammar it does not name are laid out from their
//! tokens and brackets, so grammar added later keeps its text.

mod tokens;

use crate::syntax::{self, Diagnostics, Problem, Sources};
use tokens::{Kind, Token};

/// Format `source` (named `name` in diagnostics). A file that does not parse is not touched:
/// its parse diagnostics come back instead.
pub fn format(name: &str, source: &str) -> Result<String, Diagnostics> {
    let mut sources = Sources::default();
    let id = sources.add(name, source);
    let parsed_text = sources.get(id).map(|f| f.text.clone()).unwrap_or_default();
    if let Err(problems) = syntax::parse_file(id, &parsed_text) {
        return Err(Diagnostics {
            problems: problems.into_iter().map(|p| p.resolve(&sources)).collect(),
        });
    }
    let text = source
        .strip_prefix(crate::syntax::source::BOM)
        .unwrap_or(source);
    match tokens::tokens(text) {
        Ok(toks) => Ok(layout(text, &toks)),
        Err(tokens::Unparsable) => Err(Diagnostics {
            problems: vec![
                Problem::new(
                    "dps::fmt::unparsable",
                    format!("`{name}` parses for the checker but not for the formatter"),
                )
                .help("this is a bug in dps fmt; please report it with the file"),
            ],
        }),
    }
}

fn is_open(src: &str, t: &Token) -> bool {
    t.kind == Kind::Punct && matches!(t.text(src), "{" | "(")
}

fn is_close(src: &str, t: &Token) -> bool {
    t.kind == Kind::Punct && matches!(t.text(src), "}" | ")")
}

/// Keywords after which a `(` is an operand, not a call's argument list (`at (1, 3)`).
fn spaced_before_paren(word: &str) -> bool {
    matches!(
        word,
        "at" | "and"
            | "or"
            | "not"
            | "when"
            | "where"
            | "in"
            | "set"
            | "on"
            | "for"
            | "until"
            | "expect"
            | "emit"
            | "from"
            | "as"
            | "noise"
            | "sends"
            | "observe"
    )
}

/// Whether a space goes between two tokens on one line.
fn space(src: &str, p: &Token, n: &Token) -> bool {
    let (pt, nt) = (p.text(src), n.text(src));
    if n.is_comment() {
        return true;
    }
    if p.is_comment() {
        return !(n.kind == Kind::Punct && matches!(nt, "," | ";" | ")"));
    }
    if p.unary {
        return false;
    }
    if n.kind == Kind::Punct {
        match nt {
            "," | ";" | ")" | "%" => return false,
            // Kept apart only where joining would make another operator.
            "." | ".." | "::" => return matches!(pt, "." | ".." | "::" | ":"),
            ":" => return matches!(pt, ":" | "::"),
            "(" => {
                return !(pt == "("
                    || (p.kind == Kind::Word && (pt == "cell" || !spaced_before_paren(pt))));
            }
            "}" => return pt != "{",
            _ => {}
        }
    }
    if p.kind == Kind::Punct && matches!(pt, "(" | "." | ".." | "::") {
        return false;
    }
    let wordish = |t: &Token| matches!(t.kind, Kind::Word | Kind::Number | Kind::Str);
    if wordish(p) && wordish(n) && !n.spaced_before {
        return false;
    }
    true
}

/// An exploded bracket still open while laying out.
struct Open {
    /// Indentation of the line it opened on.
    indent: usize,
    /// Where the bracket is in the source.
    at: usize,
    /// Its token index.
    token: usize,
}

/// Lay the tokens out.
fn layout(src: &str, toks: &[Token]) -> String {
    let n = toks.len();
    // Brackets: each one's partner, and which span lines (exploded).
    let mut partner: Vec<Option<usize>> = vec![None; n];
    let mut stack = Vec::new();
    for (i, t) in toks.iter().enumerate() {
        if is_open(src, t) {
            stack.push(i);
        } else if is_close(src, t)
            && let Some(o) = stack.pop()
        {
            partner[o] = Some(i);
            partner[i] = Some(o);
        }
    }
    // broken[k]: tokens before index k that start a line.
    let mut broken = vec![0usize; n + 1];
    for (i, t) in toks.iter().enumerate() {
        broken[i + 1] = broken[i] + usize::from(t.newlines_before > 0 && i > 0);
    }
    let mut exploded = vec![false; n];
    for o in 0..n {
        if let Some(c) = partner[o]
            && c > o
        {
            let spans_lines = broken[c + 1] - broken[o + 1] > 0;
            if toks[o].forced_open || spans_lines {
                exploded[o] = true;
                exploded[c] = true;
            }
        }
    }
    // The next token that is not a comment, at or after each index (comment lines are
    // indented as what follows them).
    let mut next_code: Vec<Option<usize>> = vec![None; n + 1];
    for i in (0..n).rev() {
        next_code[i] = if toks[i].is_comment() {
            next_code[i + 1]
        } else {
            Some(i)
        };
    }
    // The last token before each index that is not a comment.
    let mut code_before: Vec<Option<usize>> = vec![None; n];
    for i in 1..n {
        code_before[i] = if toks[i - 1].is_comment() {
            code_before[i - 1]
        } else {
            Some(i - 1)
        };
    }
    let opens = |i: usize| exploded[i] && is_open(src, &toks[i]);
    let closes = |i: usize| exploded[i] && is_close(src, &toks[i]);

    let mut out = String::with_capacity(src.len() + src.len() / 8);
    let mut open: Vec<Open> = Vec::new();
    let mut line_indent = 0;
    let mut prev: Option<usize> = None;
    let mut prev_code: Option<usize> = None;
    for (i, t) in toks.iter().enumerate() {
        let mut breaks = t.newlines_before.min(2);
        if let Some(p) = prev {
            let trailing_comment = t.is_comment() && t.newlines_before == 0;
            let forced = toks[p].kind == Kind::LineComment
                || (!trailing_comment
                    && (t.item_start
                        || t.block_item_start
                        || prev_code.is_some_and(opens)
                        || closes(i)));
            if forced {
                breaks = breaks.max(1);
            }
            if opens(p) || closes(i) {
                breaks = breaks.min(1);
            }
        } else {
            breaks = 0;
        }
        if prev.is_none() || breaks > 0 {
            while out.ends_with(' ') {
                out.pop();
            }
            for _ in 0..breaks {
                out.push('\n');
            }
            line_indent = if closes(i) {
                open.last().map(|o| o.indent).unwrap_or(0)
            } else {
                let base = open.last().map(|o| o.indent + 2).unwrap_or(0);
                let starts_element = if t.is_comment() {
                    match next_code[i] {
                        Some(k) => closes(k) || starts_element(src, toks, &code_before, k, &open),
                        None => true,
                    }
                } else {
                    starts_element(src, toks, &code_before, i, &open)
                };
                base + if starts_element { 0 } else { 2 }
            };
            out.extend(std::iter::repeat_n(' ', line_indent));
        } else if let Some(p) = prev
            && space(src, &toks[p], t)
        {
            out.push(' ');
        }
        out.push_str(t.text(src));
        if opens(i) {
            open.push(Open {
                indent: line_indent,
                at: t.start,
                token: i,
            });
        } else if closes(i) {
            open.pop();
        }
        prev = Some(i);
        if !t.is_comment() {
            prev_code = Some(i);
        }
    }
    while out.ends_with(' ') {
        out.pop();
    }
    if !out.is_empty() {
        out.push('\n');
    }
    out
}

/// Whether token `i`, first on its line, starts an element of the innermost open bracket's
/// list (or a top-level item) rather than continuing one.
fn starts_element(
    src: &str,
    toks: &[Token],
    code_before: &[Option<usize>],
    i: usize,
    open: &[Open],
) -> bool {
    let t = &toks[i];
    let Some(bracket) = open.last() else {
        return t.item_start;
    };
    if t.block_item_start {
        return true;
    }
    if let Some(b) = code_before[i]
        && (b == bracket.token
            || (toks[b].kind == Kind::Punct && matches!(toks[b].text(src), "," | ";")))
    {
        return true;
    }
    t.parent_start.is_some_and(|ps| ps < bracket.at)
}

#[cfg(test)]
mod tests {
    use super::format;

    fn f(s: &str) -> String {
        match format("t.dps", s) {
            Ok(s) => s,
            Err(d) => panic!("{d}"),
        }
    }

    #[test]
    fn spacing_is_canonical() {
        assert_eq!(
            f("grid   5 x 5\nbody hand{at:(0,0)}\n"),
            "grid 5 x 5\nbody hand { at: (0, 0) }\n"
        );
        assert_eq!(
            f("rule r : on reach when body b=>set b.at=( x , y )"),
            "rule r: on reach when body b => set b.at = (x, y)\n"
        );
        assert_eq!(
            f("property p: float 0 .. 1 = 0.5\naction reach (x : column, y: row)"),
            "property p: float 0..1 = 0.5\naction reach(x: column, y: row)\n"
        );
    }

    #[test]
    fn items_take_a_line_each_and_blocks_explode() {
        assert_eq!(
            f("grid 5 x 5 body hand { at: (0, 0) }  agent { bootstrap grasp bootstrap release }"),
            "grid 5 x 5\nbody hand { at: (0, 0) }\nagent {\n  bootstrap grasp\n  bootstrap release\n}\n"
        );
        assert_eq!(
            f("object o { a: 1,\n      b: 2 }"),
            "object o {\n  a: 1,\n  b: 2\n}\n"
        );
    }

    #[test]
    fn continuation_lines_are_indented_and_comments_kept() {
        let src = "// head\n\n\n\nrule r: on grasp   // trailing\n// before when\n      when body b\n=> set b.grip = 1.0 /* end */\n";
        assert_eq!(
            f(src),
            "// head\n\nrule r: on grasp // trailing\n  // before when\n  when body b\n  => set b.grip = 1.0 /* end */\n"
        );
    }

    #[test]
    fn unary_minus_and_signed_numbers() {
        assert_eq!(
            f("rule r: on reach when body b => set b.grip = - b.grip - -1 * 2"),
            "rule r: on reach when body b => set b.grip = -b.grip - -1 * 2\n"
        );
        assert_eq!(f("property p: int -5..5"), "property p: int -5..5\n");
    }

    #[test]
    fn a_file_that_does_not_parse_is_not_formatted() {
        let e = format("t.dps", "grid 5 x").unwrap_err();
        assert_eq!(e.codes(), vec!["dps::parse::syntax"]);
    }
}
