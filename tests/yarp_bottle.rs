//! Bottle text and binary forms: every Bottle reads back as itself (no server needed).

use dps::yarp::{Bottle, Value};
use proptest::prelude::*;

fn value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        any::<i32>().prop_map(Value::Int),
        // 64-bit only outside the 32-bit range: inside it, YARP reads a number back as int32
        prop_oneof![i64::MIN..(i32::MIN as i64), (i32::MAX as i64 + 1)..i64::MAX]
            .prop_map(Value::Int64),
        any::<f64>().prop_map(Value::Float),
        "[a-zA-Z_][a-zA-Z0-9_.-]{0,8}".prop_map(Value::Str),
        any::<String>().prop_map(Value::Str),
        "[a-z]{1,4}".prop_map(|w| Value::vocab(&w)),
        proptest::collection::vec(any::<u8>(), 0..6).prop_map(Value::Blob),
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        proptest::collection::vec(inner, 0..6).prop_map(Value::List)
    })
}

fn bottle() -> impl Strategy<Value = Bottle> {
    proptest::collection::vec(value(), 0..8).prop_map(Bottle)
}

proptest! {
    #[test]
    fn text_round_trip(b in bottle()) {
        let text = b.to_string();
        let back = Bottle::parse(&text).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        prop_assert_eq!(back, b, "text was {}", text);
    }

    #[test]
    fn binary_round_trip(b in bottle()) {
        let bytes = b.to_bytes();
        let (back, used) = Bottle::from_bytes(&bytes).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(used, bytes.len());
        prop_assert_eq!(back, b);
    }

    #[test]
    fn arbitrary_text_never_panics(s in any::<String>()) {
        let _ = Bottle::parse(&s);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..64)) {
        let _ = Bottle::from_bytes(&bytes);
    }
}

#[test]
fn strings_that_look_like_other_things_are_quoted() {
    let b = Bottle(vec![
        Value::str("12"),
        Value::str("true"),
        Value::str("inf"),
        Value::str(""),
        Value::str("a b"),
        Value::str("say \"hi\"\n"),
        Value::str("x1.5"),
    ]);
    assert_eq!(
        b.to_string(),
        r#""12" "true" "inf" "" "a b" "say \"hi\"\n" x1.5"#
    );
    assert_eq!(Bottle::parse(&b.to_string()).unwrap(), b);
}

#[test]
fn yarp_text_forms() {
    // as the real `yarp rpcserver --echo` printed them (docs/hardware.md, reference notes)
    let b = Bottle::parse("take (-0.3 0.0 0.05) left").unwrap();
    assert_eq!(
        b.to_string(),
        "take (-0.299999999999999988898 0.0 0.0500000000000000027756) left"
    );
    assert_eq!(
        Bottle::parse("[home] all").unwrap().to_string(),
        "[home] all"
    );
    assert_eq!(
        Bottle::parse("true false null").unwrap().0,
        vec![Value::Vocab(49), Value::Vocab(0), Value::vocab("null")]
    );
    assert_eq!(
        Bottle::parse("0x1F -7 +3").unwrap().0,
        vec![Value::Int(31), Value::Int(-7), Value::Int(3)]
    );
    assert_eq!(
        Bottle::parse("1,2").unwrap().0,
        vec![Value::Int(1), Value::Int(2)]
    );
}

#[test]
fn the_open_scanner_follows_lists_strings_and_vocabs_across_pieces() {
    use dps::yarp::bottle::OpenScanner;
    let mut s = OpenScanner::default();
    s.feed(b"take (1 (2");
    assert!(s.is_open());
    s.feed(b"\n) 3");
    assert!(s.is_open());
    s.feed(b")");
    assert!(!s.is_open());
    // brackets inside a string do not count, an escaped quote does not close it
    s.feed(b" \"a ( \\\" b");
    assert!(s.is_open());
    s.feed(b"\"");
    assert!(!s.is_open());
    // a vocab or blob is open until it closes; `[` inside a word is a letter
    s.feed(b" [ack");
    assert!(s.is_open());
    s.feed(b"] {1 2");
    assert!(s.is_open());
    s.feed(b"} a[b");
    assert!(!s.is_open());
}

#[test]
fn lists_nested_past_the_limit_are_refused_where_they_go_too_deep() {
    let deep = format!("{}{}", "(".repeat(65), ")".repeat(65));
    let err = Bottle::parse(&deep).unwrap_err();
    assert_eq!(err.offset, 64, "{err}");
    let ok = format!("{}{}", "(".repeat(64), ")".repeat(64));
    assert!(Bottle::parse(&ok).is_ok());
    // many lists side by side are not nesting
    assert!(Bottle::parse(&"(a) ".repeat(1000)).is_ok());
}
