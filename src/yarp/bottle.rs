//! YARP Bottles: the nested lists every YARP port speaks, in their text and binary forms.
//!
//! The text form follows YARP 3.5's `BottleImpl::fromString` / `toString` (floats printed as
//! C's `%.21g` with `.0` added to whole numbers, strings quoted only when they must be, vocabs
//! as `[ack]`); the binary form is the one the `tcp` carrier carries (`BottleImpl::synch`):
//! a list tag (`256`, or `256 | tag` when every element has the same primitive type and the
//! per-element tags are left out), a count, then the elements.

use std::fmt;

/// One element of a Bottle.
#[derive(Clone, Debug)]
pub enum Value {
    /// A 32-bit integer (YARP's default integer).
    Int(i32),
    /// A 64-bit integer, for values that do not fit 32 bits.
    Int64(i64),
    /// A 64-bit float.
    Float(f64),
    /// A string.
    Str(String),
    /// A vocab: up to four characters packed into 32 bits (`[ack]`, `[nack]`, `[ok]`).
    Vocab(u32),
    /// Raw bytes (`{1 2 3}` in text).
    Blob(Vec<u8>),
    /// A nested list (`(1 2 3)` in text).
    List(Vec<Value>),
}

/// A whole message: a list of values.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bottle(pub Vec<Value>);

/// Why a text or binary Bottle could not be read; `offset` is a byte offset in the input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BottleError {
    pub offset: usize,
    pub reason: String,
}

impl fmt::Display for BottleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (at byte {})", self.reason, self.offset)
    }
}

/// Binary tags, as in YARP's `Bottle.h`.
pub mod tag {
    pub const INT8: i32 = 32;
    pub const INT16: i32 = 64;
    pub const INT32: i32 = 1;
    pub const INT64: i32 = 1 + 16;
    pub const VOCAB32: i32 = 1 + 8;
    pub const FLOAT32: i32 = 128;
    pub const FLOAT64: i32 = 2 + 8;
    pub const STRING: i32 = 4;
    pub const BLOB: i32 = 4 + 8;
    pub const LIST: i32 = 256;
    pub const DICT: i32 = 512;
    /// The bits that name a primitive type inside a list tag.
    pub const UNIT_MASK: i32 =
        INT8 | INT16 | INT32 | INT64 | FLOAT32 | FLOAT64 | VOCAB32 | STRING | BLOB;
    /// The bits that say "a list" or "a dictionary".
    pub const GROUP_MASK: i32 = LIST | DICT;
}

/// The vocab code of a short word: its first four bytes, little-endian (`Vocab32::encode`).
pub fn vocab_code(word: &str) -> u32 {
    let mut code = 0u32;
    for (i, b) in word.bytes().take(4).enumerate() {
        code |= (b as u32) << (8 * i);
    }
    code
}

/// The word a vocab code stands for (`Vocab32::decode`): bytes up to the first zero.
pub fn vocab_word(code: u32) -> String {
    let bytes: Vec<u8> = code
        .to_le_bytes()
        .into_iter()
        .take_while(|&b| b != 0)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

impl Value {
    /// The vocab for `word` (only its first four characters survive, as in YARP).
    pub fn vocab(word: &str) -> Value {
        Value::Vocab(vocab_code(word))
    }

    /// A string value.
    pub fn str(s: impl Into<String>) -> Value {
        Value::Str(s.into())
    }

    /// The value as text when it is a string or a vocab (YARP code often accepts either).
    pub fn as_word(&self) -> Option<String> {
        match self {
            Value::Str(s) => Some(s.clone()),
            Value::Vocab(v) => Some(vocab_word(*v)),
            _ => None,
        }
    }

    /// The value as a number, when it is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Int64(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }

    /// The binary tag of this value.
    pub fn code(&self) -> i32 {
        match self {
            Value::Int(_) => tag::INT32,
            Value::Int64(_) => tag::INT64,
            Value::Float(_) => tag::FLOAT64,
            Value::Str(_) => tag::STRING,
            Value::Vocab(_) => tag::VOCAB32,
            Value::Blob(_) => tag::BLOB,
            Value::List(items) => tag::LIST | specialisation(items),
        }
    }
}

// Floats compare bit for bit, so that a Bottle that round-trips compares equal even with NaN.
impl PartialEq for Value {
    fn eq(&self, other: &Self) -> bool {
        use Value::*;
        match (self, other) {
            (Int(a), Int(b)) => a == b,
            (Int64(a), Int64(b)) => a == b,
            (Float(a), Float(b)) => a.to_bits() == b.to_bits(),
            (Str(a), Str(b)) => a == b,
            (Vocab(a), Vocab(b)) => a == b,
            (Blob(a), Blob(b)) => a == b,
            (List(a), List(b)) => a == b,
            _ => false,
        }
    }
}

impl Bottle {
    pub fn new(items: Vec<Value>) -> Self {
        Bottle(items)
    }

    /// Parse YARP's text form, e.g. `take (-0.3 0.0 0.05) left` or `[ack]`.
    pub fn parse(text: &str) -> Result<Bottle, BottleError> {
        let mut p = TextParser {
            src: text.as_bytes(),
            pos: 0,
            depth: 0,
        };
        let items = p.items(None)?;
        Ok(Bottle(items))
    }

    pub fn get(&self, i: usize) -> Option<&Value> {
        self.0.get(i)
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The binary form the `tcp` carrier carries.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let spec = specialisation(&self.0);
        put_i32(&mut out, tag::LIST | spec);
        write_list_body(&mut out, &self.0, spec);
        out
    }

    /// Read the binary form; returns the Bottle and how many bytes it took.
    pub fn from_bytes(bytes: &[u8]) -> Result<(Bottle, usize), BottleError> {
        let mut r = BinReader { src: bytes, pos: 0 };
        let code = r.i32()?;
        if code & tag::LIST == 0 {
            return Err(BottleError {
                offset: 0,
                reason: format!("expected a list tag, found {code}"),
            });
        }
        let items = r.list_body(code & tag::UNIT_MASK, 0)?;
        Ok((Bottle(items), r.pos))
    }
}

impl fmt::Display for Bottle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_items(f, &self.0)
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Int(i) => write!(f, "{i}"),
            Value::Int64(i) => write!(f, "{i}"),
            Value::Float(x) => f.write_str(&format_float(*x)),
            Value::Str(s) => f.write_str(&quote(s)),
            Value::Vocab(0) => f.write_str("false"),
            Value::Vocab(49) => f.write_str("true"),
            Value::Vocab(v) => write!(f, "[{}]", vocab_word(*v)),
            Value::Blob(bytes) => {
                f.write_str("{")?;
                for (i, b) in bytes.iter().enumerate() {
                    if i > 0 {
                        f.write_str(" ")?;
                    }
                    write!(f, "{b}")?;
                }
                f.write_str("}")
            }
            Value::List(items) => {
                f.write_str("(")?;
                write_items(f, items)?;
                f.write_str(")")
            }
        }
    }
}

fn write_items(f: &mut fmt::Formatter<'_>, items: &[Value]) -> fmt::Result {
    for (i, v) in items.iter().enumerate() {
        if i > 0 {
            f.write_str(" ")?;
        }
        write!(f, "{v}")?;
    }
    Ok(())
}

/// A float as YARP prints it: `%.21g`, plus `.0` when that looks like an integer.
pub fn format_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    const P: i32 = 21;
    // `{:.20e}` is exact decimal rounding of the binary value, as glibc's printf is.
    let sci = format!("{:.*e}", (P - 1) as usize, x);
    let (mantissa, exp) = match sci.split_once('e') {
        Some((m, e)) => (m.to_string(), e.parse::<i32>().unwrap_or(0)),
        None => (sci.clone(), 0),
    };
    let mut s = if !(-4..P).contains(&exp) {
        let m = trim_fraction(&mantissa);
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{m}e{sign}{:02}", exp.abs())
    } else {
        let decimals = (P - 1 - exp).max(0) as usize;
        trim_fraction(&format!("{:.*}", decimals, x))
    };
    if !s.contains('.') && !s.contains('e') {
        s.push_str(".0");
    }
    s
}

fn trim_fraction(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// A string as YARP prints it inside a Bottle: bare when it is a plain word, else quoted.
///
/// YARP leaves `inf`, `nan` and `null` bare, and then reads them back as a float or a vocab;
/// they are quoted here so that they read back as strings.
pub fn quote(s: &str) -> String {
    let mut need = s.is_empty() || matches!(s, "true" | "false" | "inf" | "nan" | "null");
    for (i, ch) in s.bytes().enumerate() {
        if need {
            break;
        }
        if !(ch.is_ascii_alphabetic() || ch == b'_') {
            let numberish = ch.is_ascii_digit() || ch == b'.' || ch == b'-';
            if !numberish || i == 0 {
                need = true;
            }
        }
    }
    if !need {
        return s.to_string();
    }
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\0' => out.push_str("\\0"),
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The primitive tag shared by every element, or 0 (YARP's `subCoder`).
fn specialisation(items: &[Value]) -> i32 {
    let first = match items.first() {
        Some(v) => v.code(),
        None => return 0,
    };
    if first & tag::GROUP_MASK != 0 {
        return 0;
    }
    if items.iter().all(|v| v.code() == first) {
        first
    } else {
        0
    }
}

fn put_i32(out: &mut Vec<u8>, x: i32) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn write_list_body(out: &mut Vec<u8>, items: &[Value], spec: i32) {
    put_i32(out, items.len() as i32);
    for v in items {
        if spec == 0 {
            put_i32(out, v.code());
        }
        write_raw(out, v);
    }
}

fn write_raw(out: &mut Vec<u8>, v: &Value) {
    match v {
        Value::Int(i) => put_i32(out, *i),
        Value::Int64(i) => out.extend_from_slice(&i.to_le_bytes()),
        Value::Float(x) => out.extend_from_slice(&x.to_le_bytes()),
        Value::Vocab(c) => out.extend_from_slice(&c.to_le_bytes()),
        Value::Str(s) => {
            put_i32(out, s.len() as i32);
            out.extend_from_slice(s.as_bytes());
        }
        Value::Blob(b) => {
            put_i32(out, b.len() as i32);
            out.extend_from_slice(b);
        }
        Value::List(items) => write_list_body(out, items, specialisation(items)),
    }
}

/// Deepest nesting accepted from the wire, so that a hostile message cannot exhaust the stack.
const MAX_DEPTH: usize = 64;

struct BinReader<'a> {
    src: &'a [u8],
    pos: usize,
}

impl BinReader<'_> {
    fn err(&self, reason: impl Into<String>) -> BottleError {
        BottleError {
            offset: self.pos,
            reason: reason.into(),
        }
    }

    fn take(&mut self, n: usize) -> Result<&[u8], BottleError> {
        if self.src.len() - self.pos < n {
            return Err(self.err(format!(
                "message ends early: wanted {n} more bytes, {} left",
                self.src.len() - self.pos
            )));
        }
        let s = &self.src[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn i32(&mut self) -> Result<i32, BottleError> {
        let b = self.take(4)?;
        Ok(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn len(&mut self) -> Result<usize, BottleError> {
        let at = self.pos;
        let n = self.i32()?;
        // every element takes at least one byte, so a count beyond what is left is garbage
        // (and no reason to allocate)
        if n < 0 || n as usize > self.src.len() - self.pos {
            return Err(BottleError {
                offset: at,
                reason: format!("impossible length {n}"),
            });
        }
        Ok(n as usize)
    }

    fn list_body(&mut self, spec: i32, depth: usize) -> Result<Vec<Value>, BottleError> {
        if depth > MAX_DEPTH {
            return Err(self.err("lists nested too deeply"));
        }
        let n = self.len()?;
        let mut items = Vec::with_capacity(n.min(1024));
        for _ in 0..n {
            let code = if spec == 0 { self.i32()? } else { spec };
            items.push(self.raw(code, depth)?);
        }
        Ok(items)
    }

    fn raw(&mut self, code: i32, depth: usize) -> Result<Value, BottleError> {
        Ok(match code {
            tag::INT8 => Value::Int(self.take(1)?[0] as i8 as i32),
            tag::INT16 => {
                let b = self.take(2)?;
                Value::Int(i16::from_le_bytes([b[0], b[1]]) as i32)
            }
            tag::INT32 => Value::Int(self.i32()?),
            tag::INT64 => {
                let b = self.take(8)?;
                Value::Int64(i64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
            }
            tag::VOCAB32 => Value::Vocab(self.i32()? as u32),
            tag::FLOAT32 => {
                let b = self.take(4)?;
                Value::Float(f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64)
            }
            tag::FLOAT64 => {
                let b = self.take(8)?;
                Value::Float(f64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
            }
            tag::STRING => {
                let n = self.len()?;
                let at = self.pos;
                let mut b = self.take(n)?;
                // YARP before 3.0 counted a final NUL in the length
                if b.last() == Some(&0) {
                    b = &b[..b.len() - 1];
                }
                match std::str::from_utf8(b) {
                    Ok(s) => Value::Str(s.to_string()),
                    Err(_) => {
                        return Err(BottleError {
                            offset: at,
                            reason: "a string is not valid UTF-8".into(),
                        });
                    }
                }
            }
            tag::BLOB => {
                let n = self.len()?;
                Value::Blob(self.take(n)?.to_vec())
            }
            c if c & tag::LIST != 0 && c & tag::DICT == 0 => {
                Value::List(self.list_body(c & tag::UNIT_MASK, depth + 1)?)
            }
            c => return Err(self.err(format!("unknown value tag {c}"))),
        })
    }
}

struct TextParser<'a> {
    src: &'a [u8],
    pos: usize,
    /// Lists open at `pos` (kept as the parser descends, so checking it costs nothing).
    depth: usize,
}

impl TextParser<'_> {
    fn err(&self, at: usize, reason: impl Into<String>) -> BottleError {
        BottleError {
            offset: at,
            reason: reason.into(),
        }
    }

    fn skip_space(&mut self) {
        while self.pos < self.src.len()
            && matches!(self.src[self.pos], b' ' | b'\t' | b'\n' | b'\r' | b',')
        {
            self.pos += 1;
        }
    }

    /// Values up to `close` (or the end of the input when `close` is `None`).
    fn items(&mut self, close: Option<(u8, usize)>) -> Result<Vec<Value>, BottleError> {
        let mut items = Vec::new();
        loop {
            self.skip_space();
            match (self.src.get(self.pos), close) {
                (None, None) => return Ok(items),
                (None, Some((c, open))) => {
                    return Err(self.err(open, format!("unclosed `{}`", opener(c))));
                }
                (Some(&b), Some((c, _))) if b == c => {
                    self.pos += 1;
                    return Ok(items);
                }
                (Some(&b), _) if b == b')' || b == b']' || b == b'}' => {
                    return Err(self.err(self.pos, format!("unexpected `{}`", b as char)));
                }
                _ => items.push(self.value()?),
            }
        }
    }

    fn value(&mut self) -> Result<Value, BottleError> {
        let start = self.pos;
        match self.src[self.pos] {
            b'(' => {
                if self.depth >= MAX_DEPTH {
                    return Err(self.err(start, "lists nested too deeply"));
                }
                self.pos += 1;
                self.depth += 1;
                let items = self.items(Some((b')', start)));
                self.depth -= 1;
                Ok(Value::List(items?))
            }
            b'"' => self.string(),
            b'[' => {
                let end = self.src[self.pos..]
                    .iter()
                    .position(|&b| b == b']')
                    .ok_or_else(|| self.err(start, "unclosed `[`"))?;
                let word = &self.src[self.pos + 1..self.pos + end];
                self.pos += end + 1;
                let word = std::str::from_utf8(word)
                    .map_err(|_| self.err(start, "a vocab is not valid UTF-8"))?;
                Ok(Value::vocab(word))
            }
            b'{' => {
                let end = self.src[self.pos..]
                    .iter()
                    .position(|&b| b == b'}')
                    .ok_or_else(|| self.err(start, "unclosed `{`"))?;
                let inner =
                    std::str::from_utf8(&self.src[self.pos + 1..self.pos + end]).unwrap_or("");
                let mut bytes = Vec::new();
                for tok in inner
                    .split([' ', ',', '\t', '\n', '\r'])
                    .filter(|t| !t.is_empty())
                {
                    let b = tok
                        .parse::<i64>()
                        .map_err(|_| self.err(start, format!("`{tok}` is not a byte in a blob")))?;
                    bytes.push(b as u8);
                }
                self.pos += end + 1;
                Ok(Value::Blob(bytes))
            }
            _ => {
                while self.pos < self.src.len()
                    && !matches!(
                        self.src[self.pos],
                        b' ' | b'\t' | b'\n' | b'\r' | b',' | b'(' | b')' | b'"'
                    )
                {
                    self.pos += 1;
                }
                let tok = std::str::from_utf8(&self.src[start..self.pos])
                    .map_err(|_| self.err(start, "a word is not valid UTF-8"))?;
                Ok(classify(tok))
            }
        }
    }

    fn string(&mut self) -> Result<Value, BottleError> {
        let start = self.pos;
        self.pos += 1;
        let mut bytes = Vec::new();
        loop {
            match self.src.get(self.pos) {
                None => return Err(self.err(start, "unclosed string")),
                Some(b'"') => {
                    self.pos += 1;
                    break;
                }
                Some(b'\\') => {
                    let esc = self
                        .src
                        .get(self.pos + 1)
                        .ok_or_else(|| self.err(start, "unclosed string"))?;
                    bytes.push(match esc {
                        b'n' => b'\n',
                        b'r' => b'\r',
                        b'0' => 0,
                        other => *other,
                    });
                    self.pos += 2;
                }
                Some(&b) => {
                    bytes.push(b);
                    self.pos += 1;
                }
            }
        }
        String::from_utf8(bytes)
            .map(Value::Str)
            .map_err(|_| self.err(start, "a string is not valid UTF-8"))
    }
}

/// Whether text read so far leaves a list, string, vocab or blob open, so that a Bottle split
/// over several lines goes on: fed each new piece once, it never rescans what it has seen
/// (a reader that re-parsed the whole message at each line would be quadratic).
#[derive(Clone, Debug, Default)]
pub struct OpenScanner {
    depth: usize,
    in_string: bool,
    escape: bool,
    /// Inside `[…]` or `{…}`: the closing byte.
    closer: Option<u8>,
    /// Inside a bare word (where `[` and `{` are ordinary characters).
    in_word: bool,
}

impl OpenScanner {
    pub fn feed(&mut self, text: &[u8]) {
        for &b in text {
            if self.in_string {
                if self.escape {
                    self.escape = false;
                } else if b == b'\\' {
                    self.escape = true;
                } else if b == b'"' {
                    self.in_string = false;
                }
                continue;
            }
            if let Some(c) = self.closer {
                if b == c {
                    self.closer = None;
                }
                continue;
            }
            let boundary = matches!(b, b' ' | b'\t' | b'\n' | b'\r' | b',' | b'(' | b')' | b'"');
            match b {
                b'"' => self.in_string = true,
                b'(' => self.depth += 1,
                b')' => self.depth = self.depth.saturating_sub(1),
                b'[' if !self.in_word => self.closer = Some(b']'),
                b'{' if !self.in_word => self.closer = Some(b'}'),
                _ => {}
            }
            self.in_word = !boundary && self.closer.is_none();
        }
    }

    /// True while the text cannot be a whole Bottle yet.
    pub fn is_open(&self) -> bool {
        self.depth > 0 || self.in_string || self.closer.is_some()
    }
}

fn opener(close: u8) -> char {
    match close {
        b')' => '(',
        b']' => '[',
        _ => '{',
    }
}

/// A bare word: an integer, a float, `true`/`false`/`null`, or a string (YARP's `smartAdd`).
fn classify(tok: &str) -> Value {
    match tok {
        "true" => return Value::Vocab(49),
        "false" => return Value::Vocab(0),
        "null" => return Value::vocab("null"),
        "inf" => return Value::Float(f64::INFINITY),
        "-inf" => return Value::Float(f64::NEG_INFINITY),
        "nan" => return Value::Float(f64::NAN),
        _ => {}
    }
    let first = tok.as_bytes()[0];
    if !(first.is_ascii_digit() || first == b'+' || first == b'-' || first == b'.') {
        return Value::Str(tok.to_string());
    }
    let body = tok.strip_prefix('+').unwrap_or(tok);
    let (neg, digits) = match body.strip_prefix('-') {
        Some(d) => (true, d),
        None => (false, body),
    };
    if let Some(hex) = digits
        .strip_prefix("0x")
        .or_else(|| digits.strip_prefix("0X"))
    {
        if !hex.is_empty()
            && hex.len() <= 8
            && let Ok(v) = i64::from_str_radix(hex, 16)
        {
            return int_value(if neg { -v } else { v });
        }
        return Value::Str(tok.to_string());
    }
    if digits.bytes().all(|b| b.is_ascii_digit()) && !digits.is_empty() {
        if let Ok(v) = body.parse::<i64>() {
            return int_value(v);
        }
        return Value::Str(tok.to_string());
    }
    let floaty = digits
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-'));
    if floaty && let Ok(x) = body.parse::<f64>() {
        return Value::Float(x);
    }
    Value::Str(tok.to_string())
}

fn int_value(v: i64) -> Value {
    match i32::try_from(v) {
        Ok(i) => Value::Int(i),
        Err(_) => Value::Int64(v),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_print_as_yarp_does() {
        assert_eq!(format_float(-0.3), "-0.299999999999999988898");
        assert_eq!(format_float(0.0), "0.0");
        assert_eq!(format_float(0.05), "0.0500000000000000027756");
        assert_eq!(format_float(2.0), "2.0");
        assert_eq!(format_float(-0.0), "-0.0");
        assert_eq!(format_float(1e25), "1.0000000000000000906e+25");
        assert_eq!(format_float(1.5e-7), "1.49999999999999993212e-07");
        assert_eq!(format_float(1e20), "100000000000000000000.0");
        assert_eq!(format_float(1e21), "1e+21");
        assert_eq!(format_float(1e-5), "1.0000000000000000818e-05");
        assert_eq!(format_float(0.0001), "0.000100000000000000004792");
    }

    #[test]
    fn words_and_numbers() {
        let b = Bottle::parse("take (-0.3 0.0 0.05) left [ack] \"two words\" 7 1e3 99999999999")
            .unwrap();
        assert_eq!(
            b.0,
            vec![
                Value::str("take"),
                Value::List(vec![
                    Value::Float(-0.3),
                    Value::Float(0.0),
                    Value::Float(0.05)
                ]),
                Value::str("left"),
                Value::vocab("ack"),
                Value::str("two words"),
                Value::Int(7),
                Value::Float(1000.0),
                Value::Int64(99_999_999_999),
            ]
        );
        assert_eq!(
            b.to_string(),
            "take (-0.299999999999999988898 0.0 0.0500000000000000027756) left [ack] \"two words\" 7 1000.0 99999999999"
        );
    }

    #[test]
    fn vocab_keeps_four_characters() {
        assert_eq!(Bottle::parse("[release]").unwrap().to_string(), "[rele]");
        assert_eq!(vocab_code("ack"), 0x006b_6361);
    }

    #[test]
    fn broken_text_is_an_error() {
        assert_eq!(Bottle::parse("(1 2").unwrap_err().offset, 0);
        assert!(Bottle::parse("1 2)").is_err());
        assert!(Bottle::parse("\"abc").is_err());
        assert!(Bottle::parse("[ack").is_err());
    }

    #[test]
    fn ack_in_binary() {
        // one vocab: the list is specialised (256 | 9) and the element tag left out
        let b = Bottle(vec![Value::vocab("ack")]);
        assert_eq!(b.to_bytes(), [9, 1, 0, 0, 1, 0, 0, 0, b'a', b'c', b'k', 0]);
        // the unspecialised form, as other writers send it, reads the same
        let plain = [0, 1, 0, 0, 1, 0, 0, 0, 9, 0, 0, 0, b'a', b'c', b'k', 0];
        assert_eq!(Bottle::from_bytes(&plain).unwrap(), (b, 16));
    }

    #[test]
    fn same_bytes_as_yarp_rpc_sends() {
        // captured from the real `yarp rpc` (YARP 3.5) typing `[ack]` and `(1 2 3) 4`
        let ack = "09 01 00 00 01 00 00 00 61 63 6b 00";
        let nested = "00 01 00 00 02 00 00 00 01 01 00 00 03 00 00 00 01 00 00 00 02 00 00 00 \
                      03 00 00 00 01 00 00 00 04 00 00 00";
        let hex = |b: &[u8]| {
            b.iter()
                .map(|x| format!("{x:02x}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        assert_eq!(hex(&Bottle::parse("[ack]").unwrap().to_bytes()), ack);
        let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
        assert_eq!(
            hex(&Bottle::parse("(1 2 3) 4").unwrap().to_bytes()),
            squash(nested)
        );
    }

    #[test]
    fn mixed_list_in_binary() {
        let b = Bottle::parse("hi 3").unwrap();
        assert_eq!(
            b.to_bytes(),
            [
                0, 1, 0, 0, 2, 0, 0, 0, 4, 0, 0, 0, 2, 0, 0, 0, b'h', b'i', 1, 0, 0, 0, 3, 0, 0, 0
            ]
        );
    }

    #[test]
    fn truncated_binary_is_an_error() {
        let bytes = Bottle::parse("hello (1 2 3) 4.5").unwrap().to_bytes();
        for cut in 0..bytes.len() {
            assert!(Bottle::from_bytes(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        assert!(Bottle::from_bytes(&bytes).is_ok());
    }
}
