//! f64 twin of the SHADE unit (`cube3_rtl::shade`): the same Phong model in
//! real arithmetic with the exact transform, light and half-way vectors.
//!
//! `g = T·D`; `diff = |g·L| / |g|`, `nh = |g·H| / |g|` (0 for `g = 0`);
//! `spec = nh^n`; per premultiplied channel
//! `c' = min(α, c·(ka + kd·diff) + α·ks·spec)`.

/// Phong terms of a gradient `g` (any scale): `(diff, nh)`.
pub fn terms(g: [f64; 3], l: [f64; 3], h: [f64; 3]) -> (f64, f64) {
    let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    if n == 0.0 {
        return (0.0, 0.0);
    }
    let dot = |v: [f64; 3]| {
        ((g[0] * v[0] + g[1] * v[1] + g[2] * v[2]) / n)
            .abs()
            .min(1.0)
    };
    (dot(l), dot(h))
}

/// `T·D`.
pub fn transform(t: &[[f64; 3]; 3], d: [f64; 3]) -> [f64; 3] {
    t.map(|r| r[0] * d[0] + r[1] * d[1] + r[2] * d[2])
}

/// Shade a premultiplied sample `[α, r, g, b]` (values in `[0, 1]`) with
/// gradient `g`; `k = [ka, kd, ks]`, `n` the specular exponent.
pub fn shade(
    g: [f64; 3],
    l: [f64; 3],
    h: [f64; 3],
    k: [f64; 3],
    n: u32,
    leaf: [f64; 4],
) -> [f64; 4] {
    let (diff, nh) = terms(g, l, h);
    let i = k[0] + k[1] * diff;
    let s = k[2] * nh.powi(n as i32);
    let a = leaf[0];
    let c = |x: f64| (x * i + a * s).min(a);
    [a, c(leaf[1]), c(leaf[2]), c(leaf[3])]
}
