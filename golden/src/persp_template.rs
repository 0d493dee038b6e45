//! f64 twin of the PERSP_TEMPLATE unit: per ray `r` of slope `a_r` and
//! slice `s`, `ξ_r[s] = ⌊a_r·(s + o)⌋` and the relative weight
//! `(a_r·(s + o) − P_r) / (P_r+1 − P_r)` with `P_r = ξ_r[s] + o·Δ_r[s]`,
//! `P_r+1 = 1 + ξ_r+1[s] + o·Δ_r+1[s]` (positions relative to the base
//! column of ray `r`).

/// One axis: `(ξ, weight)` per slice `0 ..= n` (outer) and ray (inner);
/// the last ray's weights are 0.
pub fn axis(slopes: &[f64], o: f64, n: usize) -> Vec<Vec<(i64, f64)>> {
    axis_on(slopes, o, slopes, o, 0.0, n)
}

/// [`axis`] with the discrete rays `ξ` stepped by other slopes and offset
/// (`step_slopes`, `step_o`: the rtl template's quantized ones, so that
/// both walk the same voxels) and the weights placing each sample at its
/// exact position `a·(s + o)` between them (clamped to `[0, 1]`, which
/// matters only where rounding moved a ray across a voxel boundary); the
/// rays start `start` (a sub-pixel pass's shift, `[0, 1)`) of a base pixel
/// on.
pub fn axis_on(
    step_slopes: &[f64],
    step_o: f64,
    slopes: &[f64],
    o: f64,
    start: f64,
    n: usize,
) -> Vec<Vec<(i64, f64)>> {
    let xi = |r: usize, s: usize| (start + step_slopes[r] * (s as f64 + step_o)).floor();
    (0..=n)
        .map(|s| {
            (0..slopes.len())
                .map(|r| {
                    let x = xi(r, s);
                    let w = if r + 1 < slopes.len() {
                        let p0 = x + o * (xi(r, s + 1) - x);
                        let y = xi(r + 1, s);
                        let p1 = 1.0 + y + o * (xi(r + 1, s + 1) - y);
                        ((start + slopes[r] * (s as f64 + o) - p0) / (p1 - p0)).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    (x as i64, w)
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    /// At equal slopes the twin is the parallel twin.
    #[test]
    fn equal_slopes_are_the_parallel_twin() {
        let t = super::axis(&[0.4; 3], 0.3, 20);
        let p = crate::template::eval(0.4, 0.0, 0.3, 20);
        for s in 0..=20 {
            assert_eq!(t[s][0].0, p[s].x);
            assert!((t[s][0].1 - p[s].wx).abs() < 1e-15);
        }
    }
}
