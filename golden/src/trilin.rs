//! f64 twin of the TRILIN unit: tri-linear interpolation by the paper's
//! Eq. 2, written as the eight-term sum (not as a chain of lerps, so the twin
//! does not share the rtl model's structure).
//!
//! Voxels are indexed `p[i + 2j + 4k]` (`i` along x, `j` along y, `k` front /
//! back plane), the order of the TRILIN ports. Weights are real numbers in
//! `[0, 1]`: `a` along x (`wx`), `b` along y (`wy`), `c` along the major axis
//! (`wz`).

/// Eq. 2 in f64: `Σ p_ijk · (i ? a : 1−a) · (j ? b : 1−b) · (k ? c : 1−c)`.
pub fn eval(p: &[f64; 8], wz: f64, wx: f64, wy: f64) -> f64 {
    let mut s = 0.0;
    for (n, &v) in p.iter().enumerate() {
        let (i, j, k) = (n & 1, (n >> 1) & 1, (n >> 2) & 1);
        let fx = if i == 1 { wx } else { 1.0 - wx };
        let fy = if j == 1 { wy } else { 1.0 - wy };
        let fz = if k == 1 { wz } else { 1.0 - wz };
        s += v * fx * fy * fz;
    }
    s
}

/// Eq. 2 in exact integer arithmetic for integer voxels and `wb`-bit weights
/// (`raw / 2^wb`): returns `N` with `exact = N / 2^(3·wb)`.
///
/// Exact for voxels below `2^32` and `wb ≤ 24` (`N < 2^(32 + 3·25)`), so
/// error bounds can be checked to the last bit rather than to f64 precision.
pub fn eval_exact_scaled(p: &[u32; 8], wz: u32, wx: u32, wy: u32, wb: u32) -> i128 {
    assert!(wb <= 24, "eval_exact_scaled: wb = {wb} > 24");
    let one = 1i128 << wb;
    let (wz, wx, wy) = (wz as i128, wx as i128, wy as i128);
    let mut s = 0i128;
    for (n, &v) in p.iter().enumerate() {
        let (i, j, k) = (n & 1, (n >> 1) & 1, (n >> 2) & 1);
        let fx = if i == 1 { wx } else { one - wx };
        let fy = if j == 1 { wy } else { one - wy };
        let fz = if k == 1 { wz } else { one - wz };
        s += v as i128 * fx * fy * fz;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trilin_golden_corners_select_voxels() {
        let p = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        for n in 0..8 {
            let (i, j, k) = ((n & 1) as f64, ((n >> 1) & 1) as f64, ((n >> 2) & 1) as f64);
            assert_eq!(eval(&p, k, i, j), p[n]);
        }
        assert_eq!(eval(&p, 0.5, 0.5, 0.5), 4.5);
    }

    #[test]
    fn trilin_golden_exact_matches_f64() {
        let p = [10u32, 200, 3, 4000, 5, 60000, 7, 65535];
        let n = eval_exact_scaled(&p, 17, 200, 255, 8);
        let f = eval(
            &p.map(|v| v as f64),
            17.0 / 256.0,
            200.0 / 256.0,
            255.0 / 256.0,
        );
        assert!((n as f64 / (1u64 << 24) as f64 - f).abs() < 1e-9);
    }
}
