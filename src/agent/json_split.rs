//! Finding the elements of one top-level array in a JSON text without parsing them, so that a
//! large memory's schemas can be read on every core (issue 9).
//!
//! The scan only has to find where things are, not to check them: what it finds is then read
//! by serde_json, which checks every part (each element on its own, and the rest of the text
//! with the array emptied). Anything the scan does not expect makes it give up, and the caller
//! reads the text as one (the reader that also says where an error is).

use std::ops::Range;

/// The byte ranges of the elements of the array that is the value of the top-level key `key`
/// of the JSON object `text`, and the byte range of the array itself (brackets included).
/// `None` when `text` is not an object with such a key before any other odd thing (a key with
/// escapes, a value that is not an array, a trailing comma, an unbalanced bracket), or when an
/// element is shorter than `min_len` bytes: it cannot be what the caller reads (and a hostile
/// text of a hundred million one-byte elements would need gigabytes of ranges).
pub(crate) fn array_of(
    text: &str,
    key: &str,
    min_len: usize,
) -> Option<(Range<usize>, Vec<Range<usize>>)> {
    let b = text.as_bytes();
    let mut i = skip_ws(b, 0);
    if b.get(i) != Some(&b'{') {
        return None;
    }
    i += 1;
    loop {
        // A key.
        i = skip_ws(b, i);
        if b.get(i) != Some(&b'"') {
            return None;
        }
        let end = string_end(b, i)?;
        let name = &b[i + 1..end - 1];
        if name.contains(&b'\\') {
            return None;
        }
        i = skip_ws(b, end);
        if b.get(i) != Some(&b':') {
            return None;
        }
        i = skip_ws(b, i + 1);
        if name == key.as_bytes() {
            return elements_in_halves(b, i, min_len, SPLIT_AT);
        }
        // Its value, skipped.
        i = skip_ws(b, value_end(b, i)?);
        match b.get(i) {
            Some(b',') => i += 1,
            _ => return None,
        }
    }
}

/// Texts from this many bytes on are scanned in two halves, one on each core.
const SPLIT_AT: usize = 1 << 20;

/// [`elements`], found in two halves at once when the text from `start` on is `split_at`
/// bytes or more: the first half is scanned from the array's start, the second from an
/// element that seems to start in the middle (a `{` after `}` and `,`). The first half's scan
/// reads the text exactly as the whole scan does, and the result is used only if it meets
/// that element at an element's start; so the ranges are those of [`elements`], and otherwise
/// the text is scanned as one (a `},{` inside a string only costs the second half's work).
fn elements_in_halves(
    b: &[u8],
    start: usize,
    min_len: usize,
    split_at: usize,
) -> Option<(Range<usize>, Vec<Range<usize>>)> {
    let mid = start + (b.len() - start) / 2;
    let cut = (b.len() - start >= split_at && b.get(start) == Some(&b'['))
        .then(|| element_after(b, mid))
        .flatten();
    let Some(cut) = cut else {
        return elements(b, start, min_len);
    };
    let (first, second) = rayon::join(
        || elements_from(b, skip_ws(b, start + 1), min_len, Some(cut)),
        || elements_from(b, cut, min_len, None),
    );
    match (first, second) {
        (Some((_, mut first)), Some((end, second))) => {
            first.extend(second);
            Some((start..end, first))
        }
        _ => elements(b, start, min_len),
    }
}

/// The first `{` from `from` on that follows a `,` that follows a `}` (whitespace apart).
fn element_after(b: &[u8], from: usize) -> Option<usize> {
    let before = |mut i: usize| {
        while i > 0 && matches!(b[i - 1], b' ' | b'\n' | b'\r' | b'\t') {
            i -= 1;
        }
        (i > 0).then(|| (i - 1, b[i - 1]))
    };
    (from..b.len()).find(|&i| {
        b[i] == b'{'
            && before(i)
                .is_some_and(|(j, c)| c == b',' && before(j).is_some_and(|(_, c)| c == b'}'))
    })
}

/// The elements of an array from the element starting at `at`: to the array's end (and one
/// past its closing bracket), or, given a `cut`, those before it if an element starts exactly
/// there (and `cut`).
fn elements_from(
    b: &[u8],
    at: usize,
    min_len: usize,
    cut: Option<usize>,
) -> Option<(usize, Vec<Range<usize>>)> {
    let mut out = Vec::new();
    let mut i = at;
    loop {
        match cut {
            Some(c) if i == c => return Some((i, out)),
            Some(c) if i > c => return None,
            _ => {}
        }
        let end = value_end(b, i)?;
        if end - i < min_len {
            return None;
        }
        out.push(i..end);
        i = skip_ws(b, end);
        match b.get(i) {
            Some(b',') => i = skip_ws(b, i + 1),
            Some(b']') if cut.is_none() => return Some((i + 1, out)),
            _ => return None,
        }
    }
}

/// The array starting at `start`: its range and its elements' ranges (trimmed).
fn elements(b: &[u8], start: usize, min_len: usize) -> Option<(Range<usize>, Vec<Range<usize>>)> {
    if b.get(start) != Some(&b'[') {
        return None;
    }
    let i = skip_ws(b, start + 1);
    if b.get(i) == Some(&b']') {
        return Some((start..i + 1, Vec::new()));
    }
    let (end, out) = elements_from(b, i, min_len, None)?;
    Some((start..end, out))
}

/// Where the value starting at `i` ends (one past it): a string, an object or array (to its
/// matching bracket, strings inside skipped), or a scalar (to the next delimiter).
fn value_end(b: &[u8], i: usize) -> Option<usize> {
    match *b.get(i)? {
        b'"' => string_end(b, i),
        b'{' | b'[' => {
            let mut depth = 0usize;
            let mut j = i;
            while j < b.len() {
                match b[j] {
                    b'"' => {
                        j = string_end(b, j)?;
                        continue;
                    }
                    b'{' | b'[' => depth += 1,
                    b'}' | b']' => {
                        depth -= 1;
                        if depth == 0 {
                            return Some(j + 1);
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
            None
        }
        _ => {
            let len = b[i..]
                .iter()
                .position(|c| matches!(c, b',' | b'}' | b']') || c.is_ascii_whitespace())
                .unwrap_or(b.len() - i);
            (len > 0).then_some(i + len)
        }
    }
}

/// One past the closing quote of the string whose opening quote is at `i`.
fn string_end(b: &[u8], i: usize) -> Option<usize> {
    let mut j = i + 1;
    while j < b.len() {
        match b[j] {
            b'"' => return Some(j + 1),
            b'\\' => j += 2,
            _ => j += 1,
        }
    }
    None
}

fn skip_ws(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && matches!(b[i], b' ' | b'\n' | b'\r' | b'\t') {
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    fn found<'a>(text: &'a str, key: &str) -> Option<(&'a str, Vec<&'a str>)> {
        array_of(text, key, 1).map(|(all, els)| {
            (
                &text[all],
                els.into_iter().map(|r| &text[r]).collect::<Vec<_>>(),
            )
        })
    }

    #[test]
    fn finds_the_elements_of_a_top_level_array() {
        let text = r#" { "time": 3, "odd": {"schemas": [9]}, "s": "a \" ] [ {", "schemas" :
            [ {"a": [1, {"b": "]}"}]} , 2.5e3,"x\"y", [ ] , true ], "after": [7] } "#;
        let (all, els) = found(text, "schemas").unwrap();
        assert!(all.starts_with('[') && all.ends_with(']'));
        assert_eq!(
            els,
            vec![
                r#"{"a": [1, {"b": "]}"}]}"#,
                "2.5e3",
                r#""x\"y""#,
                "[ ]",
                "true"
            ]
        );
        assert_eq!(found(text, "after").unwrap().1, vec!["7"]);
        assert_eq!(found(r#"{"schemas": []}"#, "schemas").unwrap().1.len(), 0);
        assert_eq!(found(r#"{"schemas":[ ]}"#, "schemas").unwrap().0, "[ ]");
    }

    #[test]
    fn the_halves_find_what_one_scan_finds() {
        let el = |i: usize| match i % 5 {
            0 => format!(r#"{{"a": {i}, "s": "x}},{{y"}}"#),
            1 => format!(r#"{{"b": [{{"c": {i}}}, {{"d": "]"}}], "e": "\\"}}"#),
            2 => r#"{"f": "\"}, {", "g": {"h": [1, 2]}}"#.to_string(),
            3 => format!("{{\n  \"i\": {i}\n}}"),
            _ => format!(r#"{{"j": "{}"}}"#, "},{".repeat(i % 7)),
        };
        for n in [1, 2, 3, 10, 57] {
            for sep in [",", ", ", ",\n  ", " ,"] {
                let items: Vec<String> = (0..n).map(el).collect();
                let text = format!(r#"{{"schemas": [{}], "z": 1}}"#, items.join(sep));
                let b = text.as_bytes();
                let start = text.find('[').unwrap();
                let one = elements(b, start, 1);
                assert_eq!(one.as_ref().map(|(_, e)| e.len()), Some(n), "{text}");
                assert_eq!(elements_in_halves(b, start, 1, 0), one, "{text}");
                // Cut anywhere: only a true element start is taken.
                for cut in start + 1..b.len() {
                    let first = elements_from(b, skip_ws(b, start + 1), 1, Some(cut));
                    if let Some((_, first)) = first {
                        let (_, all) = one.clone().unwrap();
                        assert_eq!(first[..], all[..first.len()], "{text} at {cut}");
                        assert!(all.get(first.len()).is_none_or(|r| r.start == cut));
                    }
                }
            }
        }
        // A malformed text gives up in halves as in one.
        let bad = r#"{"schemas": [{"a": 1}, {"b": 2}, {"c": 3}, {"d": "open]}"#;
        let start = bad.find('[').unwrap();
        assert_eq!(elements_in_halves(bad.as_bytes(), start, 1, 0), None);
    }

    #[test]
    fn gives_up_on_what_it_does_not_expect() {
        for text in [
            r#"[{"schemas": [1]}]"#,
            r#"{"schemas": {"a": 1}}"#,
            r#"{"schemas": [1, 2,]}"#,
            r#"{"schemas": [1 2]}"#,
            r#"{"sch\u0065mas": [1]}"#,
            r#"{"time": 1 "schemas": [1]}"#,
            r#"{"schemas": [1, [2}"#,
            r#"{"schemas": ["open]}"#,
            r#"{"time": 1}"#,
            "",
        ] {
            assert!(array_of(text, "schemas", 1).is_none(), "{text}");
        }
        let short = r#"{"schemas": [{"a": 1}, 2]}"#;
        assert!(array_of(short, "schemas", 2).is_none());
        assert_eq!(array_of(short, "schemas", 1).unwrap().1.len(), 2);
    }
}
