//! The scene file (TOML): volume, view, image, projection, transfer function
//! and unit widths. Unknown keys and out-of-range values are errors that name
//! the key. See `scenes/*.toml` and `docs/scenes.md`.

use crate::gradient::Method;
use crate::volume::{self, RawType, Volume};
use crate::CoreError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    volume: VolumeFile,
    #[serde(default)]
    view: ViewFile,
    #[serde(default)]
    image: ImageFile,
    #[serde(default)]
    render: RenderFile,
    #[serde(default)]
    transfer: TransferFile,
    #[serde(default)]
    widths: Widths,
    #[serde(default)]
    lighting: LightingFile,
    #[serde(default)]
    gradient: GradientFile,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LightingFile {
    enabled: Option<bool>,
    ambient: Option<f64>,
    diffuse: Option<f64>,
    specular: Option<f64>,
    shininess: Option<u32>,
    light: Option<[f64; 3]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GradientFile {
    method: Option<String>,
    opacity: Option<[f64; 2]>,
}

/// Phong lighting of a composite scene (`[lighting]`; `docs/shade.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Ambient coefficient, `[0, 1]` (default 0.2).
    pub ambient: f64,
    /// Diffuse coefficient (default 0.7).
    pub diffuse: f64,
    /// Specular coefficient (default 0.3).
    pub specular: f64,
    /// Specular exponent, 1..=128 (default 16).
    pub shininess: u32,
    /// Light direction in eye space: x right, y up, z towards the viewer
    /// (default `[0.4, 0.5, 1]`).
    pub light: [f64; 3],
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            ambient: 0.2,
            diffuse: 0.7,
            specular: 0.3,
            shininess: 16,
            light: [0.4, 0.5, 1.0],
        }
    }
}

/// Gradient-modulated opacity: `α(d) · m(|g|)` with `m` a ramp from 0 at
/// `|g| = lo` to 1 at `|g| = hi` (data units per voxel).
pub fn gradient_modulation(ramp: [f64; 2], mag: f64) -> f64 {
    let [lo, hi] = ramp;
    if mag >= hi {
        1.0
    } else if mag <= lo {
        0.0
    } else {
        (mag - lo) / (hi - lo)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VolumeFile {
    source: String,
    dims: Option<[usize; 3]>,
    bits: Option<u32>,
    path: Option<String>,
    voxel_type: Option<String>,
    frames: Option<usize>,
    first: Option<usize>,
    spacing: Option<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ViewFile {
    #[serde(default)]
    rotate: [f64; 3],
    /// Perspective: the eye's distance from the volume centre (voxels);
    /// absent or `inf`: parallel.
    eye_distance: Option<f64>,
    /// Perspective: `k × k` sub-pixel passes per frame (1..=4, default 1).
    passes: Option<usize>,
}

impl Default for ViewFile {
    fn default() -> Self {
        ViewFile {
            rotate: [0.0; 3],
            eye_distance: None,
            passes: None,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ImageFile {
    #[serde(default = "default_size")]
    size: [usize; 2],
    #[serde(default = "one")]
    zoom: f64,
}

fn default_size() -> [usize; 2] {
    [256, 256]
}
fn one() -> f64 {
    1.0
}

impl Default for ImageFile {
    fn default() -> Self {
        ImageFile {
            size: default_size(),
            zoom: 1.0,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderFile {
    projection: Option<String>,
    threshold: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct TransferFile {
    opacity: Option<Vec<[f64; 2]>>,
    color: Option<Vec<[f64; 4]>>,
}

/// Unit widths a scene may set; `None` means the unit's documented default.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Widths {
    /// TRILIN voxel bits (default: the volume's bits).
    pub voxel_bits: Option<u32>,
    /// Weight bits of the template and TRILIN.
    pub weight_bits: Option<u32>,
    /// TRILIN guard bits.
    pub guard_bits: Option<u32>,
    /// Template shear fraction bits.
    pub shear_bits: Option<u32>,
    /// Opacity / colour fraction bits (1.0 = 2^alpha_bits).
    pub alpha_bits: Option<u32>,
    /// Fraction bits of the compositing tree's nodes (default
    /// `alpha_bits`; `alpha_bits..=24`): leaves are CLASSIFY's (or SHADE's)
    /// `alpha_bits` words shifted up exactly, each Eq. 1 node rounds at
    /// `2^-tree_bits`.
    pub tree_bits: Option<u32>,
    /// Classification LUT index bits.
    pub lut_bits: Option<u32>,
    /// Rounding of every unit: trunc, toward-zero, half-up, half-even.
    pub quant: Option<String>,
    /// SHADE rsqrt LUT index bits.
    pub rsqrt_bits: Option<u32>,
    /// SHADE transform coefficient fraction bits.
    pub coef_frac: Option<u32>,
    /// Gradient-magnitude index bits of the 2D opacity LUT.
    pub mag_bits: Option<u32>,
    /// ABC 10-neighbourhood resampling weight bits.
    pub abc_weight_bits: Option<u32>,
}

/// Where the volume comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum VolumeSource {
    /// Built-in volume-sampled sphere.
    Sphere {
        /// Extent.
        dims: [usize; 3],
        /// 8 or 16.
        bits: u32,
    },
    /// Built-in Marschner–Lobb signal.
    MarschnerLobb {
        /// Extent.
        dims: [usize; 3],
        /// 8 or 16.
        bits: u32,
    },
    /// Built-in CT-like head phantom.
    Phantom {
        /// Extent.
        dims: [usize; 3],
        /// 8 or 16.
        bits: u32,
    },
    /// A headerless raw file.
    Raw {
        /// The file.
        path: PathBuf,
        /// Extent.
        dims: [usize; 3],
        /// Voxel type.
        voxel_type: RawType,
    },
    /// A NIfTI-1 or NIfTI-2 file.
    Nifti {
        /// The file.
        path: PathBuf,
    },
    /// A NRRD file (`.nrrd`, or a detached `.nhdr` header).
    Nrrd {
        /// The file.
        path: PathBuf,
    },
    /// A MetaImage file (`.mha`, or a `.mhd` header and its data file).
    MetaImage {
        /// The file.
        path: PathBuf,
    },
    /// A directory holding one DICOM series (`cube3_core::dicom`).
    Dicom {
        /// The directory.
        path: PathBuf,
    },
}

impl VolumeSource {
    /// The source for a path given on the command line, by its extension:
    /// `.nii`/`.nii.gz` NIfTI, `.nrrd`/`.nhdr` NRRD, `.mha`/`.mhd`
    /// MetaImage, a directory a DICOM series; anything else needs dims and
    /// type (raw).
    pub fn from_path(path: &Path) -> Result<VolumeSource, CoreError> {
        let s = path.to_string_lossy().to_ascii_lowercase();
        let path = path.to_path_buf();
        if path.is_dir() {
            Ok(VolumeSource::Dicom { path })
        } else if s.ends_with(".nii") || s.ends_with(".nii.gz") {
            Ok(VolumeSource::Nifti { path })
        } else if s.ends_with(".nrrd") || s.ends_with(".nhdr") {
            Ok(VolumeSource::Nrrd { path })
        } else if s.ends_with(".mha") || s.ends_with(".mhd") {
            Ok(VolumeSource::MetaImage { path })
        } else {
            Err(CoreError::Volume(format!(
                "{}: only NIfTI (.nii, .nii.gz), NRRD (.nrrd, .nhdr) and MetaImage (.mha, .mhd) files and DICOM series directories can be given without dims; for raw data set [volume] source = \"raw\", path, dims, voxel_type in the scene",
                path.display()
            )))
        }
    }

    /// Time step `t` of a series of `frames` (`first`: the number of the
    /// first file): built-ins evaluated at time `t / frames` (periods), files
    /// with the run of `#` in their name replaced by `first + t`, zero-padded.
    /// Every call builds the volume anew: nothing carries between steps.
    pub fn load_frame(&self, t: usize, frames: usize, first: usize) -> Result<Volume, CoreError> {
        let time = t as f64 / frames.max(1) as f64;
        let numbered = |p: &Path| -> Result<PathBuf, CoreError> {
            let s = p.to_string_lossy();
            let start = s.find('#').ok_or_else(|| {
                CoreError::Volume(format!(
                    "{s}: a series path needs a run of # for the frame number"
                ))
            })?;
            let len = s[start..].chars().take_while(|&c| c == '#').count();
            Ok(PathBuf::from(format!(
                "{}{:0len$}{}",
                &s[..start],
                first + t,
                &s[start + len..]
            )))
        };
        match self {
            VolumeSource::Sphere { dims, bits } => volume::builtin::sphere_at(*dims, *bits, time),
            VolumeSource::MarschnerLobb { dims, bits } => {
                volume::builtin::marschner_lobb_at(*dims, *bits, time)
            }
            VolumeSource::Phantom { dims, bits } => volume::builtin::phantom_at(*dims, *bits, time),
            VolumeSource::Raw {
                path,
                dims,
                voxel_type,
            } => volume::load_raw(&numbered(path)?, *dims, *voxel_type),
            // A path without a run of # is one 4D file: its step `first + t`.
            VolumeSource::Nifti { path } if !path.to_string_lossy().contains('#') => {
                volume::load_nifti_frame(path, first + t)
            }
            VolumeSource::Nifti { path } => volume::load_nifti(&numbered(path)?),
            VolumeSource::Nrrd { path } => crate::formats::load_nrrd(&numbered(path)?),
            VolumeSource::MetaImage { path } => crate::formats::load_metaimage(&numbered(path)?),
            VolumeSource::Dicom { path } => crate::dicom::load_dicom_series(&numbered(path)?),
        }
    }

    /// Load or build the volume.
    pub fn load(&self) -> Result<Volume, CoreError> {
        match self {
            VolumeSource::Sphere { dims, bits } => volume::builtin::sphere(*dims, *bits),
            VolumeSource::MarschnerLobb { dims, bits } => {
                volume::builtin::marschner_lobb(*dims, *bits)
            }
            VolumeSource::Phantom { dims, bits } => volume::builtin::phantom(*dims, *bits),
            VolumeSource::Raw {
                path,
                dims,
                voxel_type,
            } => volume::load_raw(path, *dims, *voxel_type),
            VolumeSource::Nifti { path } => volume::load_nifti(path),
            VolumeSource::Nrrd { path } => crate::formats::load_nrrd(path),
            VolumeSource::MetaImage { path } => crate::formats::load_metaimage(path),
            VolumeSource::Dicom { path } => crate::dicom::load_dicom_series(path),
        }
    }
}

/// How the samples of a ray become a pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Front-to-back compositing, Eq. 1 (emission–absorption).
    Composite,
    /// Maximum intensity.
    Mip,
    /// Minimum intensity (over samples inside the volume).
    MinIp,
    /// Sum of samples, scaled by the number of slices ("x-ray").
    Xray,
    /// The first sample at or above a density threshold.
    FirstOpaque {
        /// Density threshold, in data units.
        threshold: f64,
    },
}

impl Projection {
    /// The name used in scene files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Projection::Composite => "composite",
            Projection::Mip => "mip",
            Projection::MinIp => "minip",
            Projection::Xray => "xray",
            Projection::FirstOpaque { .. } => "first-opaque",
        }
    }

    /// Whether the projection reads opacity and colour (the classification LUT).
    pub fn needs_classification(&self) -> bool {
        matches!(self, Projection::Composite)
    }
}

/// Piecewise-linear transfer function over density (data units).
#[derive(Debug, Clone, PartialEq)]
pub struct Transfer {
    /// `(density, alpha)` points, densities increasing, alpha in [0, 1].
    pub opacity: Vec<[f64; 2]>,
    /// `(density, r, g, b)` points, densities increasing, colours in [0, 1].
    pub color: Vec<[f64; 4]>,
}

/// Piecewise-linear value of column `k` at `x` over points sorted by
/// column 0.
fn interp<const K: usize>(points: &[[f64; K]], k: usize, x: f64) -> f64 {
    if x <= points[0][0] {
        return points[0][k];
    }
    for w in points.windows(2) {
        if x <= w[1][0] {
            let t = if w[1][0] > w[0][0] {
                (x - w[0][0]) / (w[1][0] - w[0][0])
            } else {
                1.0
            };
            return w[0][k] + t * (w[1][k] - w[0][k]);
        }
    }
    points[points.len() - 1][k]
}

impl Transfer {
    /// The paper's §6.1 function for data of `max` (255 for 8-bit): α = 0
    /// below 80, a ramp to 0.75 at 100, 0.75 above; white.
    pub fn paper(max: f64) -> Transfer {
        let k = max / 255.0;
        Transfer {
            opacity: vec![[0.0, 0.0], [80.0 * k, 0.0], [100.0 * k, 0.75], [max, 0.75]],
            color: vec![[0.0, 1.0, 1.0, 1.0]],
        }
    }

    /// Opacity at a density.
    pub fn alpha(&self, d: f64) -> f64 {
        interp(&self.opacity, 1, d)
    }

    /// Colour at a density.
    pub fn rgb(&self, d: f64) -> [f64; 3] {
        [1, 2, 3].map(|k| interp(&self.color, k, d))
    }
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Where the scene came from (file path or "built-in").
    pub origin: String,
    /// The volume.
    pub volume: VolumeSource,
    /// Rotation in degrees about x, then y, then z.
    pub rotate: [f64; 3],
    /// Perspective: the eye's distance from the volume centre, voxels
    /// (`None`: parallel).
    pub eye_distance: Option<f64>,
    /// Perspective: `k × k` sub-pixel passes per frame, their base images
    /// interleaved into one of `k` times the resolution (1: one pass).
    pub passes: usize,
    /// Output image size `[width, height]`.
    pub size: [usize; 2],
    /// Zoom (1: the volume diagonal fits the smaller image side).
    pub zoom: f64,
    /// Projection mode.
    pub projection: Projection,
    /// Transfer function.
    pub transfer: Transfer,
    /// Unit widths.
    pub widths: Widths,
    /// Phong lighting (`None`: unlit, emission–absorption only).
    pub lighting: Option<Lighting>,
    /// The gradient method when something reads a gradient (default 10).
    pub gradient_method: Method,
    /// Gradient-modulated opacity ramp `[lo, hi]` (data units per voxel).
    pub gradient_opacity: Option<[f64; 2]>,
    /// Time steps of a dynamic (4D) volume (`None`: static).
    pub frames: Option<usize>,
    /// Number of the first file of a series.
    pub first: usize,
    /// Voxel spacing `[sx, sy, sz]` (`[volume] spacing`), overriding the
    /// file's (`None`: the volume's own, `Volume::spacing`).
    pub spacing: Option<[f64; 3]>,
}

impl Scene {
    /// The built-in default scene (`make demo`): the CT-like phantom at
    /// 256×256×225, 8-bit, the paper's transfer function and view (70° about
    /// x, 45° about y), 256×256 image, composite.
    pub fn builtin_default() -> Scene {
        Scene {
            origin: "built-in".into(),
            volume: VolumeSource::Phantom {
                dims: [256, 256, 225],
                bits: 8,
            },
            rotate: [70.0, 45.0, 0.0],
            eye_distance: None,
            passes: 1,
            size: [256, 256],
            zoom: 1.0,
            projection: Projection::Composite,
            transfer: Transfer::paper(255.0),
            widths: Widths::default(),
            lighting: Some(Lighting::default()),
            gradient_method: Method::N10,
            gradient_opacity: None,
            frames: None,
            first: 0,
            spacing: None,
        }
    }

    /// The voxel spacing a render uses: the scene's, else the volume's.
    pub fn spacing_of(&self, vol: &Volume) -> [f64; 3] {
        self.spacing.unwrap_or(vol.spacing)
    }

    /// The parallel view of `vol` (its dims, the spacing of
    /// [`Scene::spacing_of`]).
    pub fn view_of(&self, vol: &Volume) -> Result<crate::view::View, CoreError> {
        crate::view::View::with_spacing(self.rotate, vol.dims, self.spacing_of(vol))
    }

    /// The perspective view of `vol` with the eye `l` from its centre.
    /// Perspective frames take isotropic voxels only (their templates and
    /// frustum weights are in voxel units): anisotropic spacing is an
    /// error saying so.
    pub fn perspective_of(
        &self,
        vol: &Volume,
        l: f64,
    ) -> Result<crate::perspective::Perspective, CoreError> {
        let sp = self.spacing_of(vol);
        if crate::view::normalized_scale(sp)? != [1.0; 3] {
            return Err(CoreError::View(format!(
                "voxel spacing {sp:?} is anisotropic: perspective views take isotropic voxels only (render it parallel, or resample)"
            )));
        }
        crate::perspective::Perspective::new(self.rotate, vol.dims, l)
    }

    /// The volume of time step `t` (the only one of a static scene).
    pub fn volume_at(&self, t: usize) -> Result<Volume, CoreError> {
        match self.frames {
            None => self.volume.load(),
            Some(n) => self.volume.load_frame(t, n, self.first),
        }
    }

    /// Whether any unit reads a gradient (so the pipeline has an ABC unit).
    pub fn needs_gradient(&self) -> bool {
        self.projection.needs_classification()
            && (self.lighting.is_some() || self.gradient_opacity.is_some())
    }

    /// Read and validate a scene file.
    pub fn load(path: &Path) -> Result<Scene, CoreError> {
        let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path, e))?;
        Scene::parse(&text, path)
    }

    /// Parse scene text; relative volume paths resolve against `path`'s directory.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, CoreError> {
        let origin = path.display().to_string();
        let err = |msg: String| CoreError::Scene {
            path: origin.clone(),
            msg,
        };
        let f: SceneFile =
            toml::from_str(text).map_err(|e| err(e.to_string().trim_end().to_string()))?;
        let base = path.parent().unwrap_or(Path::new("."));
        let v = &f.volume;
        let dims = |default: [usize; 3]| -> Result<[usize; 3], CoreError> {
            let d = v.dims.unwrap_or(default);
            volume::check_dims(d).map_err(|e| err(format!("volume.dims: {e}")))?;
            Ok(d)
        };
        let bits = match v.bits {
            None => 8,
            Some(b @ (8 | 16)) => b,
            Some(b) => return Err(err(format!("volume.bits = {b}: allowed 8 or 16"))),
        };
        let needs_path = |what: &str| -> Result<PathBuf, CoreError> {
            let p = v
                .path
                .as_ref()
                .ok_or_else(|| err(format!("volume.path is required for source = \"{what}\"")))?;
            Ok(base.join(p))
        };
        let volume = match v.source.as_str() {
            "sphere" => VolumeSource::Sphere { dims: dims([64, 64, 64])?, bits },
            "marschner-lobb" => VolumeSource::MarschnerLobb { dims: dims([64, 64, 64])?, bits },
            "phantom" => VolumeSource::Phantom { dims: dims([256, 256, 225])?, bits },
            "raw" => {
                let d = v.dims.ok_or_else(|| err("volume.dims is required for source = \"raw\"".into()))?;
                volume::check_dims(d).map_err(|e| err(format!("volume.dims: {e}")))?;
                let t = v.voxel_type.as_deref().ok_or_else(|| err("volume.voxel_type is required for source = \"raw\" (u8, u16le, u16be)".into()))?;
                VolumeSource::Raw { path: needs_path("raw")?, dims: d, voxel_type: RawType::parse(t).map_err(|e| err(format!("volume.voxel_type: {e}")))? }
            }
            "nifti" => VolumeSource::Nifti { path: needs_path("nifti")? },
            "nrrd" => VolumeSource::Nrrd { path: needs_path("nrrd")? },
            "metaimage" => VolumeSource::MetaImage { path: needs_path("metaimage")? },
            "dicom" => VolumeSource::Dicom { path: needs_path("dicom")? },
            s => {
                return Err(err(format!(
                    "volume.source = {s:?} is not known: allowed sphere, marschner-lobb, phantom, raw, nifti, nrrd, metaimage, dicom"
                )))
            }
        };
        if let Some(sp) = v.spacing {
            crate::view::normalized_scale(sp).map_err(|e| match e {
                CoreError::View(m) => err(format!("volume.spacing: {m}")),
                e => e,
            })?;
        }
        for (k, a) in f.view.rotate.iter().enumerate() {
            if !a.is_finite() {
                return Err(err(format!("view.rotate[{k}] = {a} is not a finite angle")));
            }
        }
        let eye_distance = match f.view.eye_distance {
            Some(l) if l.is_nan() || l <= 0.0 => {
                return Err(err(format!(
                    "view.eye_distance = {l} is not a distance: allowed a positive number of voxels, or inf for a parallel view"
                )))
            }
            Some(l) if l.is_infinite() => None,
            l => l,
        };
        let passes = f.view.passes.unwrap_or(1);
        if !(1..=4).contains(&passes) {
            return Err(err(format!(
                "view.passes = {passes} is out of range: allowed 1..=4"
            )));
        }
        if passes > 1 && eye_distance.is_none() {
            return Err(err(
                "view.passes is for perspective views: set view.eye_distance".into(),
            ));
        }
        for (k, &s) in f.image.size.iter().enumerate() {
            if s == 0 || s > 8192 {
                return Err(err(format!(
                    "image.size[{k}] = {s} is out of range: allowed 1..=8192"
                )));
            }
        }
        if !(f.image.zoom.is_finite() && f.image.zoom > 0.0 && f.image.zoom <= 64.0) {
            return Err(err(format!(
                "image.zoom = {} is out of range: allowed (0, 64]",
                f.image.zoom
            )));
        }
        let max = ((1u32 << bits) - 1) as f64;
        let projection = match f.render.projection.as_deref().unwrap_or("composite") {
            "composite" => Projection::Composite,
            "mip" => Projection::Mip,
            "minip" => Projection::MinIp,
            "xray" => Projection::Xray,
            "first-opaque" => {
                let t = f.render.threshold.ok_or_else(|| err("render.threshold is required for projection = \"first-opaque\"".into()))?;
                if !t.is_finite() || t < 0.0 {
                    return Err(err(format!("render.threshold = {t} must be a finite density ≥ 0")));
                }
                Projection::FirstOpaque { threshold: t }
            }
            p => return Err(err(format!("render.projection = {p:?} is not known: allowed composite, mip, minip, xray, first-opaque"))),
        };
        if f.render.threshold.is_some() && !matches!(projection, Projection::FirstOpaque { .. }) {
            return Err(err(
                "render.threshold is only used by projection = \"first-opaque\"".into(),
            ));
        }
        let mut transfer = Transfer::paper(max);
        if let Some(o) = f.transfer.opacity {
            check_points("transfer.opacity", o.iter().map(|p| (p[0], &p[1..])), &err)?;
            transfer.opacity = o;
        }
        if let Some(c) = f.transfer.color {
            check_points("transfer.color", c.iter().map(|p| (p[0], &p[1..])), &err)?;
            transfer.color = c;
        }
        if let Some(q) = &f.widths.quant {
            if !["trunc", "toward-zero", "half-up", "half-even"].contains(&q.as_str()) {
                return Err(err(format!("widths.quant = {q:?} is not known: allowed trunc, toward-zero, half-up, half-even")));
            }
        }
        let lf = &f.lighting;
        let lighting = if lf.enabled.unwrap_or(false) {
            if !projection.needs_classification() {
                return Err(err(format!(
                    "lighting.enabled = true needs render.projection = \"composite\" ({} reads no gradient)",
                    projection.name()
                )));
            }
            let d = Lighting::default();
            let coef = |k: &str, v: Option<f64>, def: f64| -> Result<f64, CoreError> {
                let v = v.unwrap_or(def);
                if !(0.0..=1.0).contains(&v) {
                    return Err(err(format!(
                        "lighting.{k} = {v} is out of range: allowed 0..=1"
                    )));
                }
                Ok(v)
            };
            let shininess = lf.shininess.unwrap_or(d.shininess);
            if !(1..=128).contains(&shininess) {
                return Err(err(format!(
                    "lighting.shininess = {shininess} is out of range: allowed 1..=128"
                )));
            }
            let light = lf.light.unwrap_or(d.light);
            if light.iter().any(|x| !x.is_finite()) || light.iter().all(|&x| x == 0.0) {
                return Err(err(format!(
                    "lighting.light = {light:?} must be a finite, non-zero direction"
                )));
            }
            Some(Lighting {
                ambient: coef("ambient", lf.ambient, d.ambient)?,
                diffuse: coef("diffuse", lf.diffuse, d.diffuse)?,
                specular: coef("specular", lf.specular, d.specular)?,
                shininess,
                light,
            })
        } else {
            if lf.ambient.is_some()
                || lf.diffuse.is_some()
                || lf.specular.is_some()
                || lf.shininess.is_some()
                || lf.light.is_some()
            {
                return Err(err(
                    "lighting.* is set but lighting.enabled is not true".into()
                ));
            }
            None
        };
        let gradient_method = match f.gradient.method.as_deref().unwrap_or("10") {
            "6" => Method::N6,
            "26" => Method::N26,
            "10" => Method::N10,
            m => {
                return Err(err(format!(
                    "gradient.method = {m:?} is not known: allowed \"6\", \"26\", \"10\""
                )))
            }
        };
        if let Some([lo, hi]) = f.gradient.opacity {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
                return Err(err(format!("gradient.opacity = [{lo}, {hi}] must be a ramp 0 <= lo < hi (data units per voxel)")));
            }
            if !projection.needs_classification() {
                return Err(err(format!(
                    "gradient.opacity needs render.projection = \"composite\" ({} has no opacity)",
                    projection.name()
                )));
            }
        }
        if let Some(n) = v.frames {
            if !(1..=10_000).contains(&n) {
                return Err(err(format!(
                    "volume.frames = {n} is out of range: allowed 1..=10000"
                )));
            }
            // (A NIfTI path without # is one 4D file.)
            if matches!(
                volume,
                VolumeSource::Raw { .. }
                    | VolumeSource::Nrrd { .. }
                    | VolumeSource::MetaImage { .. }
                    | VolumeSource::Dicom { .. }
            ) && !v.path.as_deref().unwrap_or("").contains('#')
            {
                return Err(err("volume.path needs a run of # for the frame number when volume.frames is set (e.g. \"scan_###.nii\"; a 4D NIfTI file needs none)".into()));
            }
        }
        if v.first.is_some() && v.frames.is_none() {
            return Err(err("volume.first is only used with volume.frames".into()));
        }
        Ok(Scene {
            origin,
            volume,
            rotate: f.view.rotate,
            eye_distance,
            passes,
            size: f.image.size,
            zoom: f.image.zoom,
            projection,
            transfer,
            widths: f.widths,
            lighting,
            gradient_method,
            gradient_opacity: f.gradient.opacity,
            frames: v.frames,
            first: v.first.unwrap_or(0),
            spacing: v.spacing,
        })
    }
}

fn check_points<'a>(
    key: &str,
    pts: impl Iterator<Item = (f64, &'a [f64])>,
    err: &dyn Fn(String) -> CoreError,
) -> Result<(), CoreError> {
    let mut last = f64::NEG_INFINITY;
    let mut n = 0;
    for (i, (d, vals)) in pts.enumerate() {
        if !d.is_finite() || d < last {
            return Err(err(format!(
                "{key}[{i}]: density {d} must be finite and not decrease"
            )));
        }
        if let Some(v) = vals.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(err(format!(
                "{key}[{i}]: value {v} is out of range: allowed 0..=1"
            )));
        }
        last = d;
        n += 1;
    }
    if n == 0 {
        return Err(err(format!("{key} needs at least one point")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Scene, CoreError> {
        Scene::parse(s, Path::new("test.toml"))
    }

    #[test]
    fn scene_minimal_and_defaults() {
        let s = parse("[volume]\nsource = \"sphere\"\n").unwrap();
        assert_eq!(s.size, [256, 256]);
        assert_eq!(s.projection, Projection::Composite);
        assert_eq!(s.transfer.alpha(90.0), 0.375);
    }

    #[test]
    fn scene_perspective_keys() {
        let s = parse("[volume]\nsource = \"sphere\"\n[view]\neye_distance = 300\npasses = 2\n")
            .unwrap();
        assert_eq!((s.eye_distance, s.passes), (Some(300.0), 2));
        let s = parse("[volume]\nsource = \"sphere\"\n[view]\neye_distance = inf\n").unwrap();
        assert_eq!((s.eye_distance, s.passes), (None, 1));
        for (text, key) in [
            ("eye_distance = nan", "view.eye_distance = NaN"),
            ("eye_distance = -4", "view.eye_distance = -4"),
            ("eye_distance = 0", "view.eye_distance = 0"),
            ("eye_distance = 300\npasses = 5", "view.passes = 5"),
            ("eye_distance = 300\npasses = 0", "view.passes = 0"),
            ("passes = 2", "view.passes is for perspective views"),
        ] {
            let e = parse(&format!("[volume]\nsource = \"sphere\"\n[view]\n{text}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
    }

    #[test]
    fn scene_errors_name_the_key() {
        let e = parse("[volume]\nsource = \"sphere\"\ncolour = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("colour"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[image]\nsize = [0, 10]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("image.size[0] = 0"), "{e}");
        let e = parse("[volume]\nsource = \"cube\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("volume.source"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[render]\nprojection = \"first-opaque\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("render.threshold"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[transfer]\nopacity = [[0, 0], [10, 1.5]]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("transfer.opacity[1]"), "{e}");
        let e = parse("[volume]\nsource = \"raw\"\npath = \"x.raw\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("volume.dims is required"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\ndims = [0, 4, 4]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("volume.dims"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[widths]\nguard = 3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("guard"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[render]\nprojection = \"mip\"\n[lighting]\nenabled = true\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lighting.enabled"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[lighting]\nenabled = true\nambient = 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lighting.ambient = 2"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[gradient]\nmethod = \"8\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gradient.method"), "{e}");
        let e = parse("[volume]\nsource = \"sphere\"\n[gradient]\nopacity = [5, 1]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gradient.opacity"), "{e}");
        let s = parse("[volume]\nsource = \"sphere\"\n[lighting]\nenabled = true\n[gradient]\nmethod = \"26\"\n").unwrap();
        assert!(s.needs_gradient() && s.gradient_method == Method::N26);
        assert!(!parse("[volume]\nsource = \"sphere\"\n")
            .unwrap()
            .needs_gradient());
    }
}
