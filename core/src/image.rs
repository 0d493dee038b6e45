//! RGB images in `[0, 1]`, the host-side warp, PNG files, and the paper's
//! error measure.
//!
//! **Error measure** (paper §6.1, "relative Euclidean error in percentage"):
//! the mean over pixels of the Euclidean distance of the RGB triples, as a
//! percentage of the largest possible distance `√3` (white against black):
//! `100 · mean(|a − b|) / √3`. The paper does not state its normalisation;
//! [`ErrorMeasure`] also reports the alternative, the mean distance relative
//! to the mean RGB length of the reference, `100 · mean|a − b| / mean|b|`.

use crate::view::View;
use crate::CoreError;
use std::path::Path;

/// An RGB image, row-major, values in `[0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rgb {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels, row-major.
    pub data: Vec<[f64; 3]>,
}

impl Rgb {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Rgb {
        Rgb {
            width,
            height,
            data: vec![[0.0; 3]; width * height],
        }
    }

    /// Pixel at (column, row).
    pub fn get(&self, x: usize, y: usize) -> [f64; 3] {
        self.data[x + self.width * y]
    }

    /// The PNG bytes (8 bits per channel, rounded to nearest).
    pub fn to_png_bytes(&self) -> Result<Vec<u8>, CoreError> {
        let mut buf = Vec::with_capacity(self.data.len() * 3);
        for p in &self.data {
            for c in p {
                buf.push((c.clamp(0.0, 1.0) * 255.0).round() as u8);
            }
        }
        let img = image::RgbImage::from_raw(self.width as u32, self.height as u32, buf)
            .ok_or_else(|| CoreError::Image("buffer size mismatch".into()))?;
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png)
            .map_err(|e| CoreError::Image(e.to_string()))?;
        Ok(out.into_inner())
    }

    /// 8-bit RGB bytes, rounded to nearest.
    pub fn to_rgb8(&self) -> Vec<u8> {
        let mut buf = Vec::with_capacity(self.data.len() * 3);
        for p in &self.data {
            for c in p {
                buf.push((c.clamp(0.0, 1.0) * 255.0).round() as u8);
            }
        }
        buf
    }

    /// Write a PNG atomically.
    pub fn save_png(&self, path: &Path) -> Result<(), CoreError> {
        crate::write_atomic(path, &self.to_png_bytes()?)
    }

    /// Read a PNG (any colour type; converted to RGB).
    pub fn load_png(path: &Path) -> Result<Rgb, CoreError> {
        let img = image::open(path)
            .map_err(|e| CoreError::Image(format!("{}: {e}", path.display())))?
            .to_rgb8();
        let (w, h) = img.dimensions();
        let data = img
            .pixels()
            .map(|p| {
                [
                    p[0] as f64 / 255.0,
                    p[1] as f64 / 255.0,
                    p[2] as f64 / 255.0,
                ]
            })
            .collect();
        Ok(Rgb {
            width: w as usize,
            height: h as usize,
            data,
        })
    }

    /// Quantize to 8 bits per channel and back, as a PNG round trip would.
    pub fn quantized(&self) -> Rgb {
        let q = |c: f64| (c.clamp(0.0, 1.0) * 255.0).round() / 255.0;
        Rgb {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(|p| p.map(q)).collect(),
        }
    }
}

/// The paper's error measure between two images (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorMeasure {
    /// `100 · mean|a − b| / √3`: the measure we report as the paper's.
    pub pct_of_max: f64,
    /// `100 · mean|a − b| / mean|b|`: the alternative normalisation.
    pub pct_of_reference: f64,
    /// Largest per-pixel distance (RGB units in [0, 1]).
    pub max_distance: f64,
}

/// Compare `a` against the reference `b` (same size).
pub fn error_measure(a: &Rgb, b: &Rgb) -> Result<ErrorMeasure, CoreError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(CoreError::Image(format!(
            "sizes differ: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let (mut sum, mut refsum, mut mx) = (0.0, 0.0, 0.0f64);
    for (p, q) in a.data.iter().zip(&b.data) {
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        sum += d;
        mx = mx.max(d);
        refsum += (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
    }
    let n = a.data.len().max(1) as f64;
    Ok(ErrorMeasure {
        pct_of_max: 100.0 * sum / n / 3f64.sqrt(),
        pct_of_reference: if refsum > 0.0 {
            100.0 * sum / refsum
        } else {
            0.0
        },
        max_distance: mx,
    })
}

/// Grey-scale difference image (Figure 12): per-pixel distance, scaled so
/// the largest distance is white (returns the image and that scale).
pub fn difference_image(a: &Rgb, b: &Rgb) -> Result<(Rgb, f64), CoreError> {
    let m = error_measure(a, b)?;
    let scale = if m.max_distance > 0.0 {
        1.0 / m.max_distance
    } else {
        1.0
    };
    let data = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(p, q)| {
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                * scale;
            [d; 3]
        })
        .collect();
    Ok((
        Rgb {
            width: a.width,
            height: a.height,
            data,
        },
        scale,
    ))
}

/// `⌊x⌋` for `|x| < 2^53` (where it is `x.floor()` exactly), without the
/// library call `f64::floor` is on the x86-64 baseline (no SSE4.1
/// `roundsd`): truncate, then step down where that rounded up.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - ((t as f64) > x) as i64
}

/// Bilinear sample of a base-plane image (`w × h`, row-major) at continuous
/// index `(i, j)`; outside is black.
#[inline(always)]
pub(crate) fn bilinear(base: &[[f64; 3]], w: usize, h: usize, i: f64, j: f64) -> [f64; 3] {
    let (i0, j0) = (floor_i64(i), floor_i64(j));
    let (fi, fj) = (i - i0 as f64, j - j0 as f64);
    let lerp = |p00: [f64; 3], p10: [f64; 3], p01: [f64; 3], p11: [f64; 3]| {
        std::array::from_fn(|c| {
            let a = p00[c] + fi * (p10[c] - p00[c]);
            let b = p01[c] + fi * (p11[c] - p01[c]);
            a + fj * (b - a)
        })
    };
    // All four pixels inside (most of an image): one bounds check for
    // the pair of rows, none per pixel.
    if i0 >= 0 && j0 >= 0 && (i0 as usize) + 1 < w && (j0 as usize) + 1 < h {
        let k = i0 as usize + w * j0 as usize;
        if let (Some(r0), Some(r1)) = (base.get(k..k + 2), base.get(k + w..k + w + 2)) {
            return lerp(r0[0], r0[1], r1[0], r1[1]);
        }
    }
    let px = |a: i64, b: i64| {
        if a < 0 || b < 0 || a >= w as i64 || b >= h as i64 {
            [0.0; 3]
        } else {
            base[a as usize + w * b as usize]
        }
    };
    lerp(
        px(i0, j0),
        px(i0 + 1, j0),
        px(i0, j0 + 1),
        px(i0 + 1, j0 + 1),
    )
}

/// The host-side warp (§2, §5): resample a base-plane image of the view onto
/// the image grid (bilinear, inverse affine map of [`View::warp_matrix`]).
pub fn warp(
    view: &View,
    base: &[[f64; 3]],
    base_size: [usize; 2],
    size: [usize; 2],
    zoom: f64,
) -> Rgb {
    let m = view.warp_matrix(size, zoom);
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let inv = [
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ];
    let mut out = Rgb::new(size[0], size[1]);
    // Bands of rows in parallel (each pixel depends on the base image
    // only), each band in tiles: a tile's pixels read a compact patch of
    // the base image, which stays in cache (row by row, a rotated view
    // walks the base image across the grain).
    use rayon::prelude::*;
    const TILE: usize = 16;
    const AHEAD: f64 = 16.0;
    let w = size[0].max(1);
    out.data
        .par_chunks_mut(w * TILE)
        .enumerate()
        .for_each(|(band, rows)| {
            let h = rows.len() / w;
            for x0 in (0..w).step_by(TILE) {
                for dy in 0..h {
                    let y = band * TILE + dy;
                    let row = &mut rows[dy * w..(dy + 1) * w];
                    for (x, px) in row.iter_mut().enumerate().skip(x0).take(TILE) {
                        let (cx, cy) = (x as f64 - m[0][2], y as f64 - m[1][2]);
                        let i = inv[0][0] * cx + inv[0][1] * cy;
                        let j = inv[1][0] * cx + inv[1][1] * cy;
                        // The base pixels a later pixel of the row reads
                        // (cache misses were most of the warp's time).
                        let cx = cx + AHEAD;
                        let (ia, ja) = (
                            floor_i64(inv[0][0] * cx + inv[0][1] * cy),
                            floor_i64(inv[1][0] * cx + inv[1][1] * cy),
                        );
                        if ia >= 0 && ja >= 0 && (ia as usize) < base_size[0] {
                            let k = ia + ja * base_size[0] as i64;
                            crate::prefetch(base, k, 2);
                            crate::prefetch(base, k + base_size[0] as i64, 2);
                        }
                        *px = bilinear(base, base_size[0], base_size[1], i, j);
                    }
                }
            }
        });
    out
}

/// The host-side warp of a perspective view (§2, Fig. 7): each pixel's
/// ray from the eye takes its region's base image (by the ray's class,
/// [`crate::perspective::Perspective::base_coords`]) at the point where it
/// meets that region's base plane, bilinearly — the central projection of
/// each base plane through the eye, a 2D projective map. Every pixel reads
/// one region; pixels whose class has no region are black. With `k × k`
/// sub-pixel passes the base images are `k` times finer (`k·w_b × k·h_b`,
/// pass `(p, q)`'s ray `(i, j)` at `(k·i + p, k·j + q)`).
pub fn warp_perspective(
    p: &crate::perspective::Perspective,
    bases: &[&[[f64; 3]]],
    k: usize,
    size: [usize; 2],
    zoom: f64,
) -> Rgb {
    let kf = k.max(1) as f64;
    use rayon::prelude::*;
    let mut out = Rgb::new(size[0], size[1]);
    let w = size[0].max(1);
    let f = p.focal(size, zoom);
    let v = &p.view;
    out.data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let dy = (y as f64 + 0.5 - size[1] as f64 / 2.0) / f;
        for (x, px) in row.iter_mut().enumerate() {
            // `Perspective::pixel_ray` with the focal length hoisted.
            let dx = (x as f64 + 0.5 - size[0] as f64 / 2.0) / f;
            let d = v.dir + dx * v.e_col + dy * v.e_row;
            if let Some((ri, [i, j])) = p.base_coords(d) {
                let [bw, bh] = p.regions[ri].size;
                *px = bilinear(bases[ri], k * bw, k * bh, kf * i, kf * j);
            }
        }
    });
    out
}

/// Write an animated PNG (APNG; viewers without APNG support show the first
/// frame) of `frames` (all the same size), `delay_ms` per frame, looping,
/// atomically.
pub fn save_apng(path: &Path, frames: &[Rgb], delay_ms: u16) -> Result<(), CoreError> {
    let first = frames
        .first()
        .ok_or_else(|| CoreError::Image("an animation needs at least one frame".into()))?;
    if frames
        .iter()
        .any(|f| (f.width, f.height) != (first.width, first.height))
    {
        return Err(CoreError::Image("animation frames differ in size".into()));
    }
    let err = |e: png::EncodingError| CoreError::Image(format!("APNG: {e}"));
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, first.width as u32, first.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames.len() as u32, 0).map_err(err)?;
        enc.set_frame_delay(delay_ms, 1000).map_err(err)?;
        let mut w = enc.write_header().map_err(err)?;
        for f in frames {
            w.write_image_data(&f.to_rgb8()).map_err(err)?;
        }
        w.finish().map_err(err)?;
    }
    crate::write_atomic(path, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_measure_white_vs_black_is_100_pct() {
        let a = Rgb {
            width: 2,
            height: 1,
            data: vec![[1.0; 3]; 2],
        };
        let b = Rgb::new(2, 1);
        let m = error_measure(&a, &b).unwrap();
        assert!((m.pct_of_max - 100.0).abs() < 1e-12);
        assert_eq!(error_measure(&b, &b).unwrap().pct_of_max, 0.0);
        assert!(error_measure(&a, &Rgb::new(3, 1)).is_err());
    }

    #[test]
    fn floor_i64_is_floor() {
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999,
            -2.999,
            1e15 + 0.5,
            -1e15 - 0.5,
            4503599627370495.5,
            -4503599627370495.5,
            1e-300,
            -1e-300,
        ] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
        let mut v = 0.1234f64;
        for _ in 0..10000 {
            v = (v * 7919.123).fract() * 2000.0 - 1000.0;
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
        }
    }

    #[test]
    fn png_roundtrip() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.png");
        let a = Rgb {
            width: 3,
            height: 2,
            data: vec![[0.0, 0.5, 1.0]; 6],
        };
        a.save_png(&p).unwrap();
        assert_eq!(Rgb::load_png(&p).unwrap(), a.quantized());
    }
}
