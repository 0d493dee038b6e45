//! A NIfTI file's orientation (`qform` / `sform`), reported, not applied:
//! cube3 renders in voxel index order (x fastest), so a file whose axes
//! run left, posterior or inferior shows mirrored against a viewer that
//! applies the affine. As nibabel chooses: the `sform` when `sform_code >
//! 0`, else the `qform` when `qform_code > 0`, else none (pixdim only).

use super::nifti::nifti_head;
use crate::CoreError;
use std::path::Path;

/// Where a file's orientation comes from and the direction of its voxel
/// axes in RAS+ world space (`R`/`L`, `A`/`P`, `S`/`I`, as nibabel's
/// `aff2axcodes`).
#[derive(Debug, Clone, PartialEq)]
pub struct Orientation {
    /// `"sform"`, `"qform"` or `"none"`.
    pub source: &'static str,
    /// One letter a voxel axis (x, y, z), e.g. `"LAS"`; `"RAS"` for none.
    pub codes: String,
    /// The 3×3 rotation-and-scale part of the affine (rows: world x, y, z).
    pub matrix: [[f64; 3]; 3],
}

impl Orientation {
    /// One line for a report.
    pub fn describe(&self) -> String {
        format!(
            "orientation {} from the {} (reported, not applied: rendered in voxel order)",
            self.codes, self.source
        )
    }
}

/// The orientation of a NIfTI-1 or NIfTI-2 file (`.nii`, `.nii.gz`), from
/// its header.
pub fn nifti_orientation(path: &Path) -> Result<Orientation, CoreError> {
    let (head, bytes, _, size) = nifti_head(path)?;
    let h = &bytes[..size];
    let little = head.little;
    let two = size == 540;
    let f = |o: usize| -> f64 {
        if two {
            let b: [u8; 8] = h[o..o + 8].try_into().expect("8 bytes");
            if little {
                f64::from_le_bytes(b)
            } else {
                f64::from_be_bytes(b)
            }
        } else {
            let b: [u8; 4] = h[o..o + 4].try_into().expect("4 bytes");
            (if little {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }) as f64
        }
    };
    let code = |o: usize| -> i32 {
        if two {
            let b: [u8; 4] = h[o..o + 4].try_into().expect("4 bytes");
            if little {
                i32::from_le_bytes(b)
            } else {
                i32::from_be_bytes(b)
            }
        } else {
            let b = [h[o], h[o + 1]];
            (if little {
                i16::from_le_bytes(b)
            } else {
                i16::from_be_bytes(b)
            }) as i32
        }
    };
    // Offsets: NIfTI-1 / NIfTI-2.
    let (qcode, scode, pix, quat, srow) = if two {
        (344, 348, 104, 352, [400, 432, 464])
    } else {
        (252, 254, 76, 256, [280, 296, 312])
    };
    let step = if two { 8 } else { 4 };
    let (source, m) = if code(scode) > 0 {
        let m = srow.map(|o| [f(o), f(o + step), f(o + 2 * step)]);
        ("sform", m)
    } else if code(qcode) > 0 {
        let (b, c, d) = (f(quat), f(quat + step), f(quat + 2 * step));
        let a = (1.0 - (b * b + c * c + d * d)).max(0.0).sqrt();
        let r = [
            [
                a * a + b * b - c * c - d * d,
                2.0 * (b * c - a * d),
                2.0 * (b * d + a * c),
            ],
            [
                2.0 * (b * c + a * d),
                a * a + c * c - b * b - d * d,
                2.0 * (c * d - a * b),
            ],
            [
                2.0 * (b * d - a * c),
                2.0 * (c * d + a * b),
                a * a + d * d - b * b - c * c,
            ],
        ];
        let qfac = if f(pix) < 0.0 { -1.0 } else { 1.0 };
        let sp = [f(pix + step), f(pix + 2 * step), f(pix + 3 * step) * qfac];
        let m = [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[i][j] * sp[j]));
        ("qform", m)
    } else {
        ("none", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    };
    if m.iter().flatten().any(|x| !x.is_finite()) {
        return Err(CoreError::Volume(format!(
            "{}: the {source} is not finite",
            path.display()
        )));
    }
    let codes = (0..3)
        .map(|j| {
            // The world axis voxel axis j runs along most.
            let (i, v) = (0..3)
                .map(|i| (i, m[i][j]))
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .expect("three axes");
            match (i, v >= 0.0) {
                (0, true) => 'R',
                (0, false) => 'L',
                (1, true) => 'A',
                (1, false) => 'P',
                (_, true) => 'S',
                (_, false) => 'I',
            }
        })
        .collect();
    Ok(Orientation {
        source,
        codes,
        matrix: m,
    })
}
