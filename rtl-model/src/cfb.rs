//! CFB_ADDR — the Cubic Frame Buffer's skewed memory organisation (paper §5,
//! ref. 7, Kaufman & Bakalash): voxel `(x, y, z)` of an `n³` volume lives in
//! memory module `k = (x + y + z) mod n` at address `a = x + n·y` of that
//! module. Each of the `n` modules holds `n²` voxels, and any beam of `n`
//! voxels along x, y or z meets every module exactly once, so a whole beam is
//! fetched in one conflict-free parallel access.
//!
//! # Formats
//! `x, y, z`: unsigned `B = ⌈log2 n⌉` bits (`< n`); `module`: `B` bits;
//! `address`: `2B` bits. The sum `x + y + z < 3n` needs `B + 2` bits; the
//! modulo is at most two conditional subtractions of `n`. Exact (bound 0).

use crate::fx::ParamError;

/// CFB_ADDR parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Params {
    /// n: volume extent and number of modules, 2..=4096 (default 256).
    pub n: u32,
}

/// The unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CfbAddr {
    n: u32,
    bits: u32,
}

impl CfbAddr {
    /// Validate and build.
    pub fn new(p: Params) -> Result<CfbAddr, ParamError> {
        ParamError::check("n", p.n as i64, 2, 4096)?;
        Ok(CfbAddr {
            n: p.n,
            bits: 32 - (p.n - 1).leading_zeros(),
        })
    }

    /// n.
    pub fn n(&self) -> u32 {
        self.n
    }

    /// B = ⌈log2 n⌉: width of a coordinate and of the module index.
    pub fn coord_bits(&self) -> u32 {
        self.bits
    }

    /// `(module, address)` of voxel `(x, y, z)`; coordinates must be `< n`.
    pub fn eval(&self, x: u32, y: u32, z: u32) -> (u32, u32) {
        debug_assert!(x < self.n && y < self.n && z < self.n);
        let mut k = x + y + z; // < 3n
        if k >= self.n {
            k -= self.n;
        }
        if k >= self.n {
            k -= self.n;
        }
        (k, x + self.n * y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cfb_beams_are_conflict_free_and_addresses_unique() {
        for n in [2u32, 3, 7, 16, 33] {
            let c = CfbAddr::new(Params { n }).unwrap();
            let mut seen = std::collections::HashSet::new();
            for a in 0..n {
                for b in 0..n {
                    for axis in 0..3 {
                        let mods: std::collections::HashSet<u32> = (0..n)
                            .map(|t| {
                                let p = match axis {
                                    0 => (t, a, b),
                                    1 => (a, t, b),
                                    _ => (a, b, t),
                                };
                                c.eval(p.0, p.1, p.2).0
                            })
                            .collect();
                        assert_eq!(
                            mods.len(),
                            n as usize,
                            "n={n}: beam along axis {axis} at ({a},{b}) has a conflict"
                        );
                    }
                    for z in 0..n {
                        assert!(
                            seen.insert(c.eval(a, b, z)),
                            "n={n}: two voxels share a module and address"
                        );
                    }
                }
            }
        }
        assert!(CfbAddr::new(Params { n: 1 }).is_err());
        assert!(CfbAddr::new(Params { n: 5000 }).is_err());
    }
}
