//! A fast hasher for the maps a selection step builds and drops, and for the memory's index
//! keys (issue 9).
//!
//! A step fills several maps keyed by schema ids, action calls and property values (which
//! member parts are done, which targets a place has, which out-links a schema has): SipHash,
//! std's default, was a tenth of a step at 1,000 schemas. These maps are memos, looked up and
//! never iterated, so neither the hash nor its quality can change what a step does; they need
//! no protection against chosen collisions (their keys are the agent's own). The memory files
//! its index keys with the same hash (`memory.rs`): deterministic, the same on every machine.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A map a selection step uses as a memo (see the module docs).
pub(crate) type StepMap<K, V> = HashMap<K, V, BuildHasherDefault<StepHasher>>;

/// A set a selection or learning step uses for lookups only (see the module docs).
pub(crate) type StepSet<K> = std::collections::HashSet<K, BuildHasherDefault<StepHasher>>;

/// The multiply-rotate word hash of rustc's `FxHasher`, with murmur3's finaliser so that
/// the low bits the table uses depend on every input bit.
#[derive(Clone, Copy, Default)]
pub(crate) struct StepHasher(u64);

impl StepHasher {
    const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

    #[inline]
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(Self::SEED);
    }
}

impl Hasher for StepHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut b = bytes;
        while let Some((w, rest)) = b.split_first_chunk::<8>() {
            self.add(u64::from_le_bytes(*w));
            b = rest;
        }
        if let Some((w, rest)) = b.split_first_chunk::<4>() {
            self.add(u64::from(u32::from_le_bytes(*w)));
            b = rest;
        }
        if let Some((w, rest)) = b.split_first_chunk::<2>() {
            self.add(u64::from(u16::from_le_bytes(*w)));
            b = rest;
        }
        if let Some(&x) = b.first() {
            self.add(u64::from(x));
        }
    }
    #[inline]
    fn write_u8(&mut self, i: u8) {
        self.add(u64::from(i));
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.add(u64::from(i));
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::{BuildHasher, Hash};

    fn hash<T: Hash>(t: &T) -> u64 {
        BuildHasherDefault::<StepHasher>::default().hash_one(t)
    }

    #[test]
    fn equal_keys_hash_equal_and_near_keys_apart() {
        assert_eq!(hash(&(3u32, true)), hash(&(3u32, true)));
        assert_ne!(hash(&(3u32, true)), hash(&(3u32, false)));
        assert_ne!(hash(&"reach"), hash(&"reacg"));
        // Every length of tail is hashed (8-, 4-, 2- and 1-byte pieces).
        let names = [
            "a",
            "ab",
            "abc",
            "abcd",
            "abcde",
            "abcdefg",
            "abcdefgh",
            "abcdefghi",
        ];
        let hs: std::collections::BTreeSet<u64> = names.iter().map(hash).collect();
        assert_eq!(hs.len(), names.len());
        assert_ne!(hash(&"abcdefgX"), hash(&"abcdefgY"));
        assert_ne!(hash(&"ab\0"), hash(&"ab"));
        assert_ne!(hash(&""), hash(&"a"));
    }

    #[test]
    fn a_step_map_is_a_map() {
        let mut m: StepMap<Vec<u32>, usize> = StepMap::default();
        for i in 0..1000u32 {
            m.insert(vec![i, i + 1], i as usize);
        }
        assert_eq!(m.len(), 1000);
        assert_eq!(m.get(&[7u32, 8][..]), Some(&7));
        assert_eq!(m.get(&[7u32, 9][..]), None);
    }
}
