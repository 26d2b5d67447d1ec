//! The properties of one perception or pattern: a small map from property name to value,
//! kept as one sorted vector.
//!
//! A perception has a handful of properties, and the agent copies whole-world states into
//! every schema it learns and every prediction it makes. A `BTreeMap` of three entries is one
//! node sized for eleven (about 450 bytes for an observation, 630 for a pattern); the sorted
//! vector holds exactly its entries, so a memory of 10^5 schemas and the states a step copies
//! are a fraction of the size (issue 9). It iterates, compares, orders and hashes exactly as
//! the `BTreeMap` it replaces: traces, memory files and every ordering stay as they were.

use std::borrow::Borrow;
use std::fmt;

use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::body::Name;

/// Property name → value, sorted by name, each name once.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Props<V>(Vec<(Name, V)>);

impl<V> Default for Props<V> {
    fn default() -> Self {
        Props(Vec::new())
    }
}

impl<V> Props<V> {
    pub fn new() -> Self {
        Props(Vec::new())
    }

    fn find<Q: Ord + ?Sized>(&self, key: &Q) -> Result<usize, usize>
    where
        Name: Borrow<Q>,
    {
        self.0.binary_search_by(|(k, _)| k.borrow().cmp(key))
    }

    pub fn get<Q: Ord + ?Sized>(&self, key: &Q) -> Option<&V>
    where
        Name: Borrow<Q>,
    {
        self.find(key).ok().map(|i| &self.0[i].1)
    }

    pub fn get_mut<Q: Ord + ?Sized>(&mut self, key: &Q) -> Option<&mut V>
    where
        Name: Borrow<Q>,
    {
        self.find(key).ok().map(|i| &mut self.0[i].1)
    }

    pub fn contains_key<Q: Ord + ?Sized>(&self, key: &Q) -> bool
    where
        Name: Borrow<Q>,
    {
        self.find(key).is_ok()
    }

    /// Sets `key` to `value`; the value it had, if any (as `BTreeMap::insert`).
    pub fn insert(&mut self, key: Name, value: V) -> Option<V> {
        match self.find(key.as_str()) {
            Ok(i) => Some(std::mem::replace(&mut self.0[i].1, value)),
            Err(i) => {
                self.0.insert(i, (key, value));
                None
            }
        }
    }

    pub fn remove<Q: Ord + ?Sized>(&mut self, key: &Q) -> Option<V>
    where
        Name: Borrow<Q>,
    {
        self.find(key).ok().map(|i| self.0.remove(i).1)
    }

    /// Keeps the entries `keep` says yes to, in order.
    pub fn retain(&mut self, mut keep: impl FnMut(&Name, &mut V) -> bool) {
        self.0.retain_mut(|(k, v)| keep(k, v));
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The same names with each value mapped by `f`, or `None` if `f` gives `None` for one.
    pub fn try_map<W>(&self, mut f: impl FnMut(&V) -> Option<W>) -> Option<Props<W>> {
        let mut out = Vec::with_capacity(self.0.len());
        for (k, v) in &self.0 {
            out.push((k.clone(), f(v)?));
        }
        Some(Props(out))
    }

    /// The entries in name order.
    pub fn iter(&self) -> Iter<'_, V> {
        Iter(self.0.iter())
    }

    pub fn iter_mut(&mut self) -> impl DoubleEndedIterator<Item = (&Name, &mut V)> {
        self.0.iter_mut().map(|(k, v)| (&*k, v))
    }

    pub fn keys(&self) -> impl DoubleEndedIterator<Item = &Name> + ExactSizeIterator + Clone {
        self.0.iter().map(|(k, _)| k)
    }

    pub fn values(&self) -> impl DoubleEndedIterator<Item = &V> + ExactSizeIterator + Clone {
        self.0.iter().map(|(_, v)| v)
    }
}

/// The entries of a [`Props`] in name order, as `(&name, &value)`.
#[derive(Clone)]
pub struct Iter<'a, V>(std::slice::Iter<'a, (Name, V)>);

impl<'a, V> Iterator for Iter<'a, V> {
    type Item = (&'a Name, &'a V);
    fn next(&mut self) -> Option<Self::Item> {
        self.0.next().map(|(k, v)| (k, v))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        self.0.size_hint()
    }
}

impl<V> DoubleEndedIterator for Iter<'_, V> {
    fn next_back(&mut self) -> Option<Self::Item> {
        self.0.next_back().map(|(k, v)| (k, v))
    }
}

impl<V> ExactSizeIterator for Iter<'_, V> {}

impl<'a, V> IntoIterator for &'a Props<V> {
    type Item = (&'a Name, &'a V);
    type IntoIter = Iter<'a, V>;
    fn into_iter(self) -> Iter<'a, V> {
        self.iter()
    }
}

impl<V> IntoIterator for Props<V> {
    type Item = (Name, V);
    type IntoIter = std::vec::IntoIter<(Name, V)>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

impl<V> Extend<(Name, V)> for Props<V> {
    fn extend<I: IntoIterator<Item = (Name, V)>>(&mut self, items: I) {
        for (k, v) in items {
            self.insert(k, v);
        }
    }
}

impl<V> FromIterator<(Name, V)> for Props<V> {
    /// As `BTreeMap`'s: sorted by name, and of a name given twice the later value.
    fn from_iter<I: IntoIterator<Item = (Name, V)>>(items: I) -> Self {
        let mut v: Vec<(Name, V)> = items.into_iter().collect();
        // A stable sort keeps equal names in the order given; the last of each run wins.
        v.sort_by(|a, b| a.0.cmp(&b.0));
        let mut out: Vec<(Name, V)> = Vec::with_capacity(v.len());
        for (k, val) in v {
            match out.last_mut() {
                Some(last) if last.0 == k => last.1 = val,
                _ => out.push((k, val)),
            }
        }
        Props(out)
    }
}

impl<V: fmt::Debug> fmt::Debug for Props<V> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_map().entries(self.iter()).finish()
    }
}

impl<V: Serialize> Serialize for Props<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.len()))?;
        for (k, v) in self {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Props<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct PropsVisitor<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for PropsVisitor<V> {
            type Value = Props<V>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a map of property names to values")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Props<V>, A::Error> {
                let mut v: Vec<(Name, V)> =
                    Vec::with_capacity(map.size_hint().unwrap_or(0).min(64));
                while let Some((k, val)) = map.next_entry::<Name, V>()? {
                    v.push((k, val));
                }
                // dps writes them sorted; anything else is sorted as `BTreeMap` would keep it.
                if v.windows(2).all(|w| w[0].0 < w[1].0) {
                    Ok(Props(v))
                } else {
                    Ok(v.into_iter().collect())
                }
            }
        }
        d.deserialize_map(PropsVisitor(std::marker::PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;
    use std::hash::BuildHasher;

    use super::*;

    fn both(items: &[(&str, i64)]) -> (Props<i64>, BTreeMap<Name, i64>) {
        let it = || items.iter().map(|&(k, v)| (Name::from(k), v));
        (it().collect(), it().collect())
    }

    #[test]
    fn it_keeps_what_a_btreemap_keeps_in_its_order() {
        let (p, b) = both(&[("y", 2), ("x", 1), ("grip", 3), ("x", 9)]);
        let ps: Vec<_> = p.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        let bs: Vec<_> = b.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        assert_eq!(ps, bs);
        assert_eq!(ps[1], ("x".to_string(), 9));
        assert_eq!(p.get("y"), Some(&2));
        assert_eq!(p.get("z"), None);
        assert_eq!(format!("{p:?}"), format!("{b:?}"));
    }

    #[test]
    fn it_orders_and_hashes_as_a_btreemap() {
        let cases: [&[(&str, i64)]; 5] = [
            &[("x", 1), ("y", 2)],
            &[("x", 1)],
            &[("x", 1), ("y", 3)],
            &[("a", 5), ("x", 1), ("y", 2)],
            &[],
        ];
        let h = std::hash::RandomState::new();
        for a in cases {
            let (pa, ba) = both(a);
            assert_eq!(h.hash_one(&pa), h.hash_one(&ba), "{a:?}");
            for b in cases {
                let (pb, bb) = both(b);
                assert_eq!(pa.cmp(&pb), ba.cmp(&bb), "{a:?} {b:?}");
                assert_eq!(pa == pb, ba == bb);
            }
        }
    }

    #[test]
    fn insert_remove_and_retain_act_as_on_a_btreemap() {
        let (mut p, mut b) = both(&[("b", 2), ("d", 4)]);
        assert_eq!(p.insert("c".into(), 3), b.insert("c".into(), 3));
        assert_eq!(p.insert("b".into(), 7), b.insert("b".into(), 7));
        assert_eq!(p.remove("d"), b.remove("d"));
        assert_eq!(p.remove("q"), b.remove("q"));
        p.retain(|_, v| *v != 3);
        b.retain(|_, v| *v != 3);
        assert_eq!(p, b.into_iter().collect());
        assert_eq!(p.len(), 1);
    }

    #[test]
    fn it_reads_and_writes_json_as_a_btreemap() {
        let text = r#"{"y":2,"x":1,"y":5}"#;
        let p: Props<i64> = serde_json::from_str(text).unwrap_or_default();
        let b: BTreeMap<Name, i64> = serde_json::from_str(text).unwrap_or_default();
        assert_eq!(p.len(), 2);
        assert_eq!(
            serde_json::to_string(&p).ok(),
            serde_json::to_string(&b).ok()
        );
        assert_eq!(
            serde_json::to_string(&p).ok().as_deref(),
            Some(r#"{"x":1,"y":5}"#)
        );
    }
}
