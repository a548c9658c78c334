//! Deterministic partition of a corpus by scenario id, for running a stage on many machines:
//! scenario `id` belongs to part `fnv1a64(id) mod N`, where `fnv1a64` is 64-bit FNV-1a over
//! the id's UTF-8 bytes. The rule depends on nothing but the id and N, so every stage, every
//! machine and every re-run picks the same scenarios for part `i/N`, and the N parts are
//! disjoint and cover the corpus.

use std::fmt;
use std::str::FromStr;

/// Part `index` of `count` (`--shard i/N`, 0 ≤ i < N).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Partition {
    /// 0-based index of this part, below `count`.
    pub index: usize,
    /// Number of parts, at least 1.
    pub count: usize,
}

/// 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Partition {
    /// The whole corpus as one part.
    pub const WHOLE: Partition = Partition { index: 0, count: 1 };

    /// Part `index` of `count`; an error message unless `count ≥ 1` and `index < count`.
    pub fn new(index: usize, count: usize) -> Result<Self, String> {
        if count == 0 || index >= count {
            return Err(format!(
                "shard {index}/{count}: need 0 <= index < count and count >= 1"
            ));
        }
        Ok(Self { index, count })
    }

    /// The part scenario `id` belongs to among `count` parts.
    pub fn of(id: &str, count: usize) -> usize {
        (fnv1a64(id.as_bytes()) % count.max(1) as u64) as usize
    }

    /// Whether scenario `id` is in this part.
    pub fn contains(&self, id: &str) -> bool {
        Self::of(id, self.count) == self.index
    }

    /// All parts of a partition into `count`.
    pub fn all(count: usize) -> impl Iterator<Item = Partition> {
        (0..count).map(move |index| Partition { index, count })
    }

    /// `part-00003-of-00008`: a folder or file stem for this part's outputs.
    pub fn stem(&self) -> String {
        format!("part-{:05}-of-{:05}", self.index, self.count)
    }
}

impl fmt::Display for Partition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Partition {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}`: expected INDEX/COUNT, e.g. 0/4"))?;
        let parse = |v: &str, what: &str| {
            v.trim()
                .parse::<usize>()
                .map_err(|e| format!("shard `{s}`: {what} `{v}`: {e}"))
        };
        Self::new(parse(i, "index")?, parse(n, "count")?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_reference_vectors() {
        // Published FNV-1a 64 test vectors (Fowler/Noll/Vo): "" and "a" and "foobar".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn parts_are_disjoint_cover_and_parse() {
        let ids: Vec<String> = (0..500).map(|k| format!("{:016x}", k * 7919)).collect();
        for n in [1, 2, 3, 8] {
            for id in &ids {
                let owners: Vec<Partition> = Partition::all(n).filter(|p| p.contains(id)).collect();
                assert_eq!(owners.len(), 1, "{id} in exactly one of {n} parts");
            }
        }
        // Roughly balanced: each of 4 parts gets 125 ± 40 of 500 ids.
        for p in Partition::all(4) {
            let k = ids.iter().filter(|id| p.contains(id)).count();
            assert!((85..=165).contains(&k), "part {p} holds {k}");
        }
        assert_eq!(
            "2/5".parse::<Partition>().unwrap(),
            Partition::new(2, 5).unwrap()
        );
        assert!("5/5".parse::<Partition>().is_err());
        assert!("1/0".parse::<Partition>().is_err());
        assert!("3".parse::<Partition>().is_err());
        assert_eq!(Partition::new(3, 8).unwrap().stem(), "part-00003-of-00008");
    }
}
