//! Sharded vector generation: one regression spread over many machines by
//! any job runner, and the shards' sets merged back (docs/vectors.md).
//!
//! Shard `k` of `N` (`--shard k/N`) generates `count / N` random vectors
//! (the first `count % N` shards one more) from its own seed,
//! [`Shard::seed`], a SplitMix64 step of the base seed and `k`: shards are
//! deterministic and independent, and no two draw the same stream. Shard 0
//! also keeps the unit's other classes (corner, exhaustive, worst-case);
//! the others keep only their random classes, renamed `random.s<k>` (shard
//! 0's too), so a merge can tell them apart. A shard left with no vectors
//! (a unit whose input space is enumerated exhaustively, in shard 0) writes
//! nothing. [`merge`] concatenates sets of the same unit, parameters and
//! layouts, in the order given, and refuses a class that appears twice (the
//! same shard merged twice).

use crate::manifest::{read_hex, ClassSpec, Manifest, VectorSet};
use crate::rng::SplitMix64;
use crate::VectorError;
use std::path::Path;

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u32,
    /// Shards in all, `>= 1`.
    pub count: u32,
}

impl Shard {
    /// The whole job as one shard.
    pub const ONE: Shard = Shard { index: 0, count: 1 };

    /// Parse `K/N` (`0 <= K < N`, `1 <= N <= 65536`).
    pub fn parse(s: &str) -> Result<Shard, VectorError> {
        let bad = || {
            VectorError::Layout(format!(
                "--shard {s:?}: expected K/N with 0 <= K < N <= 65536, e.g. 0/4"
            ))
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (u32, u32) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || n > 65536 || k >= n {
            return Err(bad());
        }
        Ok(Shard { index: k, count: n })
    }

    /// This shard's seed of the random class: the base seed itself for a
    /// single shard, else a SplitMix64 step of `base` mixed with the index.
    pub fn seed(self, base: u64) -> u64 {
        if self.count == 1 {
            return base;
        }
        SplitMix64::new(base ^ (u64::from(self.index) << 32 | 0x5348_4152)).next_u64()
    }

    /// This shard's share of `count` random vectors.
    pub fn share(self, count: usize) -> usize {
        let n = self.count as usize;
        count / n + usize::from((self.index as usize) < count % n)
    }
}

/// Keep of `set` what shard `shard` holds (module docs); `None` when
/// nothing is left. `set` was generated with the shard's share and seed.
pub fn shard_set(mut set: VectorSet, shard: Shard) -> Option<VectorSet> {
    if shard.count == 1 {
        return Some(set);
    }
    let m = &mut set.manifest;
    let mut stim = Vec::new();
    let mut expect = Vec::new();
    let mut classes = Vec::new();
    let mut coverage = std::collections::BTreeMap::new();
    for c in &m.classes {
        let random = c.name.starts_with("random");
        if !random && shard.index != 0 {
            continue;
        }
        let name = if random {
            format!("{}.s{}", c.name, shard.index)
        } else {
            c.name.clone()
        };
        if let Some(cov) = m.coverage.get(&c.name) {
            coverage.insert(name.clone(), cov.clone());
        }
        classes.push(ClassSpec {
            name,
            first: stim.len(),
            count: c.count,
        });
        stim.extend_from_slice(&set.stim[c.first..c.first + c.count]);
        expect.extend_from_slice(&set.expect[c.first..c.first + c.count]);
    }
    if stim.is_empty() {
        return None;
    }
    m.count = stim.len();
    m.classes = classes;
    m.coverage = coverage;
    set.stim = stim;
    set.expect = expect;
    Some(set)
}

/// Read a whole vector set back from its manifest (hex files validated).
pub fn read_set(manifest: &Path) -> Result<VectorSet, VectorError> {
    let m = Manifest::read(manifest)?;
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let rows = |spec: &crate::manifest::FileSpec, n| -> Result<Vec<Vec<u64>>, VectorError> {
        Ok(read_hex(&dir.join(&spec.file), spec, n)?
            .iter()
            .map(|w| spec.unpack(w))
            .collect())
    };
    let stim = rows(&m.stim, m.count)?;
    let expect = rows(&m.expect, m.count)?;
    let tables = m
        .tables
        .iter()
        .map(|t| rows(&t.spec, t.count))
        .collect::<Result<_, _>>()?;
    Ok(VectorSet {
        manifest: m,
        tables,
        stim,
        expect,
    })
}

/// One set of the sets given (module docs). The first set's seed is kept.
pub fn merge(sets: Vec<VectorSet>) -> Result<VectorSet, VectorError> {
    let mut it = sets.into_iter();
    let mut out = it
        .next()
        .ok_or_else(|| VectorError::Layout("merge: no vector sets given".into()))?;
    for s in it {
        let (a, b) = (&out.manifest, &s.manifest);
        let same = a.unit == b.unit
            && a.name == b.name
            && a.params == b.params
            && a.stim == b.stim
            && a.expect == b.expect
            && a.tables == b.tables
            && a.bound_lsb == b.bound_lsb
            && a.bound_formula == b.bound_formula
            && out.tables == s.tables;
        if !same {
            return Err(VectorError::Layout(format!(
                "merge: {} and {} are not shards of one set (unit, parameters, layouts or tables differ)",
                a.name, b.name
            )));
        }
        if let Some(c) = b
            .classes
            .iter()
            .find(|c| a.classes.iter().any(|d| d.name == c.name))
        {
            return Err(VectorError::Layout(format!(
                "merge: class {} of {} appears twice (the same shard given twice?)",
                c.name, a.name
            )));
        }
        let base = out.stim.len();
        let m = &mut out.manifest;
        for c in &s.manifest.classes {
            m.classes.push(ClassSpec {
                name: c.name.clone(),
                first: base + c.first,
                count: c.count,
            });
        }
        m.coverage.extend(s.manifest.coverage.clone());
        out.stim.extend(s.stim);
        out.expect.extend(s.expect);
        out.manifest.count = out.stim.len();
    }
    let limit = crate::memory_budget();
    let per: u64 = out.manifest.stim.word_bits.div_ceil(4) as u64
        + out.manifest.expect.word_bits.div_ceil(4) as u64
        + 2;
    if (out.stim.len() as u64).saturating_mul(per) > limit {
        return Err(VectorError::TooLarge(format!(
            "merge: {} vectors of {} do not fit half the memory available",
            out.stim.len(),
            out.manifest.name
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::{Flags, UNITS};

    #[test]
    fn shards_parse_split_and_seed_deterministically() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        for bad in ["4/4", "1/0", "x/2", "1", "-1/3", "1/70000"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let n = 10;
        let total: usize = (0..3).map(|k| Shard { index: k, count: 3 }.share(n)).sum();
        assert_eq!(total, n);
        let seeds: std::collections::HashSet<u64> = (0..8)
            .map(|k| Shard { index: k, count: 8 }.seed(1))
            .collect();
        assert_eq!(seeds.len(), 8);
        assert_eq!(Shard::ONE.seed(7), 7);
    }

    /// Every unit: the shards' union has every class of shard 0, the full
    /// random count, and every vector evaluates to its expected value.
    #[test]
    fn merged_shards_are_one_consistent_set() {
        for info in UNITS {
            let f = Flags::default();
            let whole = info.generate(&f, 90, 5).unwrap();
            let shards: Vec<VectorSet> = (0..3)
                .filter_map(|k| {
                    let s = Shard { index: k, count: 3 };
                    shard_set(info.generate(&f, s.share(90), s.seed(5)).unwrap(), s)
                })
                .collect();
            let merged = merge(shards.clone()).unwrap();
            let m = &merged.manifest;
            let random: usize = m
                .classes
                .iter()
                .filter(|c| c.name.starts_with("random"))
                .map(|c| c.count)
                .sum();
            let whole_random: usize = whole
                .manifest
                .classes
                .iter()
                .filter(|c| c.name.starts_with("random"))
                .map(|c| c.count)
                .sum();
            assert_eq!(random, whole_random, "{}", info.name);
            let live = crate::live::Live::new(info.name, &m.params).unwrap();
            for (x, y) in merged.stim.iter().zip(&merged.expect) {
                assert_eq!(&live.eval(x).unwrap(), y, "{}", info.name);
            }
            // Merging a shard twice is refused.
            if shards.len() > 1 {
                let twice = vec![shards[1].clone(), shards[1].clone()];
                assert!(merge(twice).is_err());
            }
        }
    }
}
