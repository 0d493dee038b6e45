//! f64 twin of the ABC unit (`cube3_rtl::abc`): the same differences in
//! real arithmetic, in units of the sample's value (not raw LSBs).

/// 6-neighbourhood: `(up − um, vp − vm, rp − rm)`.
pub fn eval6(um: f64, up: f64, vm: f64, vp: f64, rm: f64, rp: f64) -> [f64; 3] {
    [up - um, vp - vm, rp - rm]
}

/// 26-neighbourhood, `p[(i+1) + 3(j+1) + 9(k+1)]`, weights 1, ½, ¼ by
/// Manhattan distance 1, 2, 3 (the rtl unit's raw output is this times
/// `2^(G+2)`).
pub fn eval26(p: &[f64; 27]) -> [f64; 3] {
    let at = |a: i64, b: i64, c: i64| p[((a + 1) + 3 * (b + 1) + 9 * (c + 1)) as usize];
    let w = |x: i64, y: i64| 1.0 / f64::powi(2.0, (x.abs() + y.abs()) as i32);
    let mut d = [0.0; 3];
    for x in -1..=1i64 {
        for y in -1..=1i64 {
            d[0] += w(x, y) * (at(1, x, y) - at(-1, x, y));
            d[1] += w(x, y) * (at(x, 1, y) - at(x, -1, y));
            d[2] += w(x, y) * (at(x, y, 1) - at(x, y, -1));
        }
    }
    d
}

/// 10-neighbourhood: pairs resampled with weights `wu`, `wv` in [0, 1).
#[allow(clippy::too_many_arguments)]
pub fn eval10(
    rm: f64,
    rp: f64,
    um: [f64; 2],
    up: [f64; 2],
    vm: [f64; 2],
    vp: [f64; 2],
    wu: f64,
    wv: f64,
) -> [f64; 3] {
    let l = |p: [f64; 2], w: f64| p[0] + w * (p[1] - p[0]);
    [l(up, wu) - l(um, wu), l(vp, wv) - l(vm, wv), rp - rm]
}
