//! f64 twin of the TEMPLATE unit: the discrete ray of a parallel view in
//! real arithmetic, `X[s] = floor(dx·(s + o))`,
//! `wx[s] = frac(dx·(s + o)) − o·(X[s+1] − X[s])` (and the same along v).

/// One slice of the f64 template.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Integer step along u.
    pub x: i64,
    /// Integer step along v.
    pub y: i64,
    /// X weight in [0, 1).
    pub wx: f64,
    /// Y weight in [0, 1).
    pub wy: f64,
}

/// Steps for slices `0..=n` with shears `dx, dy` and offset `o` (admissible by Eq. 3).
pub fn eval(dx: f64, dy: f64, o: f64, n: usize) -> Vec<Step> {
    let axis = |d: f64, s: f64| (d * (s + o)).floor();
    (0..=n)
        .map(|s| {
            let s = s as f64;
            let (x, x1) = (axis(dx, s), axis(dx, s + 1.0));
            let (y, y1) = (axis(dy, s), axis(dy, s + 1.0));
            let wx = (dx * (s + o) - x - o * (x1 - x)).clamp(0.0, 1.0);
            let wy = (dy * (s + o) - y - o * (y1 - y)).clamp(0.0, 1.0);
            Step {
                x: x as i64,
                y: y as i64,
                wx,
                wy,
            }
        })
        .collect()
}
