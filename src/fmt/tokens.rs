//! The token stream the formatter lays out: the pest parse tree's leaves, the literal text
//! between them (punctuation, literal words) and the comments, each with what the tree says
//! about where it stands.
//!
//! Only a handful of rules are named here (the top level, the three blocks that always take
//! one item per line, unary minus); every other rule — including rules added to the grammar
//! after this was written — is laid out from its tokens and brackets alone, so new grammar
//! never breaks the formatter: its text comes out as written, only the whitespace changes.

use std::collections::{BTreeMap, BTreeSet};

use pest::Parser;

#[derive(pest_derive::Parser)]
#[grammar = "grammar/dps.pest"]
struct TreeParser;

/// What a token is, as far as spacing goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// An identifier, keyword or literal word (`grid`, `x`, `std`).
    Word,
    /// A number, signed or not (`5`, `-0.45`, `1e3`).
    Number,
    /// A string literal, quotes included.
    Str,
    /// Punctuation or an operator (`{`, `=>`, `..`).
    Punct,
    /// `// …` to the end of the line (trailing whitespace not included).
    LineComment,
    /// `/* … */`, printed verbatim even over several lines.
    BlockComment,
}

/// One token of the source.
#[derive(Clone, Debug)]
pub struct Token {
    pub start: usize,
    pub end: usize,
    pub kind: Kind,
    /// Line breaks in the whitespace before it (0: on the previous token's line).
    pub newlines_before: usize,
    /// Whitespace (or nothing) separated it from the previous token in the source.
    pub spaced_before: bool,
    /// The start of a top-level item (or of the `dps N` header).
    pub item_start: bool,
    /// The start of an item of a block that always takes one item per line.
    pub block_item_start: bool,
    /// The opening brace of such a block (with at least one item).
    pub forced_open: bool,
    /// A `-` that negates (no space after it).
    pub unary: bool,
    /// The smallest start of the parent of any tree node starting here: a token whose node's
    /// parent begins before the enclosing bracket is a new element of that bracket's list.
    pub parent_start: Option<usize>,
}

impl Token {
    pub fn text<'s>(&self, source: &'s str) -> &'s str {
        &source[self.start..self.end]
    }
    pub fn is_comment(&self) -> bool {
        matches!(self.kind, Kind::LineComment | Kind::BlockComment)
    }
}

/// What the parse tree says, by byte offset.
#[derive(Default)]
struct TreeFacts {
    /// Spans of the tree's leaves (nodes with no children), each one token.
    leaves: Vec<(usize, usize)>,
    item_starts: BTreeSet<usize>,
    block_item_starts: BTreeSet<usize>,
    /// Start offsets of the always-exploded blocks that have items.
    forced_blocks: BTreeSet<usize>,
    negations: BTreeSet<usize>,
    parent_start: BTreeMap<usize, usize>,
}

/// Why a file cannot be tokenised: it does not parse (the caller reports the checker's own
/// parse diagnostics, which say more).
#[derive(Debug)]
pub struct Unparsable;

/// The tokens of `source`, which must parse.
pub fn tokens(source: &str) -> Result<Vec<Token>, Unparsable> {
    let facts = tree_facts(source)?;
    let mut out = Vec::new();
    let mut at = 0;
    for &(s, e) in &facts.leaves {
        if s < at {
            continue;
        }
        lex(source, at, s, &mut out);
        let text = &source[s..e];
        if text.contains(char::is_whitespace) || text.contains("//") || text.contains("/*") {
            // A leaf of literal words with whitespace between (a rule the tree does not split).
            lex(source, s, e, &mut out);
        } else if s < e {
            push(&mut out, source, s, e, kind_of(text));
        }
        at = e;
    }
    lex(source, at, source.len(), &mut out);
    for t in out.iter_mut() {
        t.item_start = facts.item_starts.contains(&t.start);
        t.block_item_start = facts.block_item_starts.contains(&t.start);
        t.unary = t.kind == Kind::Punct && facts.negations.contains(&t.start);
        t.parent_start = facts.parent_start.get(&t.start).copied();
    }
    // The opening brace of each forced block is the first `{` inside it.
    for &b in &facts.forced_blocks {
        let from = out.partition_point(|t| t.start < b);
        if let Some(t) = out[from..]
            .iter_mut()
            .find(|t| t.kind == Kind::Punct && t.text(source) == "{")
        {
            t.forced_open = true;
        }
    }
    Ok(out)
}

fn tree_facts(source: &str) -> Result<TreeFacts, Unparsable> {
    let pairs = TreeParser::parse(Rule::file, source).map_err(|_| Unparsable)?;
    let mut f = TreeFacts::default();
    // (node, its parent's start, its depth: 1 for the file's children)
    let mut stack: Vec<(pest::iterators::Pair<Rule>, Option<usize>, usize)> =
        pairs.map(|p| (p, None, 0)).collect();
    stack.reverse();
    while let Some((p, parent, depth)) = stack.pop() {
        let span = p.as_span();
        let (s, e) = (span.start(), span.end());
        if p.as_rule() == Rule::EOI {
            continue;
        }
        if let Some(ps) = parent {
            let slot = f.parent_start.entry(s).or_insert(ps);
            *slot = (*slot).min(ps);
        }
        if depth == 1 {
            f.item_starts.insert(s);
        }
        match p.as_rule() {
            Rule::neg => {
                f.negations.insert(s);
            }
            Rule::agent_block | Rule::experiment_block | Rule::hardware_block => {
                // The keyword (and the hardware profile's name) come before the brace.
                let items: Vec<usize> = p
                    .clone()
                    .into_inner()
                    .filter(|c| {
                        !matches!(c.as_rule(), Rule::kw_agent | Rule::kw_experiment)
                            && !matches!(c.as_rule(), Rule::kw_hardware | Rule::name)
                    })
                    .map(|c| c.as_span().start())
                    .collect();
                if !items.is_empty() {
                    f.forced_blocks.insert(s);
                }
                f.block_item_starts.extend(items);
            }
            _ => {}
        }
        let string_like = p.as_rule() == Rule::string;
        let mut children: Vec<_> = if string_like {
            Vec::new()
        } else {
            p.into_inner().collect()
        };
        if children.is_empty() {
            f.leaves.push((s, e));
            continue;
        }
        children.reverse();
        for c in children {
            stack.push((c, Some(s), depth + 1));
        }
    }
    f.leaves.sort_unstable();
    Ok(f)
}

fn kind_of(text: &str) -> Kind {
    let mut chars = text.chars();
    match chars.next() {
        Some('"') => Kind::Str,
        Some(c) if c.is_ascii_digit() => Kind::Number,
        Some('-') if chars.next().is_some_and(|c| c.is_ascii_digit()) => Kind::Number,
        Some(c) if c.is_alphanumeric() || c == '_' => Kind::Word,
        _ => Kind::Punct,
    }
}

fn push(out: &mut Vec<Token>, source: &str, start: usize, end: usize, kind: Kind) {
    // Whitespace between the previous token and this one.
    let from = out.last().map(|t| t.end).unwrap_or(0);
    let gap = &source[from.min(start)..start];
    out.push(Token {
        start,
        end,
        kind,
        newlines_before: gap.matches('\n').count(),
        spaced_before: !gap.is_empty(),
        item_start: false,
        block_item_start: false,
        forced_open: false,
        unary: false,
        parent_start: None,
    });
}

/// Operators of two characters, matched before single characters.
const PAIRS: &[&str] = &["=>", "==", "!=", "<=", ">=", "..", "::"];

/// Split the text between tree leaves into comments and literal tokens.
fn lex(source: &str, from: usize, to: usize, out: &mut Vec<Token>) {
    let bytes = source.as_bytes();
    let mut i = from;
    while i < to {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let rest = &source[i..to];
        let kind = if rest.starts_with("//") {
            let line = rest.find('\n').unwrap_or(rest.len());
            let text = rest[..line].trim_end();
            i += text.len();
            Kind::LineComment
        } else if let Some(body) = rest.strip_prefix("/*") {
            i += body.find("*/").map(|k| k + 4).unwrap_or(rest.len());
            Kind::BlockComment
        } else if c == b'"' {
            let mut k = 1;
            while k < rest.len() {
                match rest.as_bytes()[k] {
                    b'\\' => k += 2,
                    b'"' => {
                        k += 1;
                        break;
                    }
                    _ => k += 1,
                }
            }
            i += k.min(rest.len());
            Kind::Str
        } else if c.is_ascii_alphanumeric() || c == b'_' {
            let word = c.is_ascii_alphabetic() || c == b'_';
            let n = rest
                .bytes()
                .take_while(|b| b.is_ascii_alphanumeric() || *b == b'_')
                .count();
            i += n;
            if word { Kind::Word } else { Kind::Number }
        } else if let Some(op) = PAIRS.iter().find(|op| rest.starts_with(**op)) {
            i += op.len();
            Kind::Punct
        } else {
            i += rest.chars().next().map(char::len_utf8).unwrap_or(1);
            Kind::Punct
        };
        push(out, source, start, i, kind);
    }
}
