//! `cube3._cube3`: the Rust side of the Python module `cube3`
//! (`python/cube3/__init__.py` is the documented interface; docs/testbench.md).
//!
//! Units evaluate on columns of `uint64` port values with the GIL released
//! (rayon over chunks; results do not depend on the thread count). Every
//! error is a Python exception naming the problem (`ValueError` for bad
//! arguments, `OSError` for files), never a panic.

use cube3_vectors::live::Live;
use cube3_vectors::manifest::{read_hex, Manifest};
use numpy::{IntoPyArray, PyArray1, PyArray3, PyReadonlyArray1};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn vector_err(e: cube3_vectors::VectorError) -> PyErr {
    match e {
        cube3_vectors::VectorError::Io { .. } => PyOSError::new_err(e.to_string()),
        e => value_err(e),
    }
}

/// A unit at one parameter set: `Unit(name, params_json)`.
#[pyclass(frozen, module = "cube3._cube3")]
struct Unit {
    live: Live,
}

#[pymethods]
impl Unit {
    #[new]
    fn new(unit: &str, params_json: &str) -> PyResult<Unit> {
        Ok(Unit {
            live: Live::from_json(unit, params_json).map_err(vector_err)?,
        })
    }

    /// The unit's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.live.unit()
    }

    /// Its full parameters as JSON (the manifest's `params`).
    #[getter]
    fn params_json(&self) -> String {
        self.live.params().to_string()
    }

    /// Input fields: (name, width, signed, frac_bits, lsb), packing order.
    #[getter]
    fn inputs(&self) -> Vec<(String, u32, bool, u32, u32)> {
        fields(self.live.inputs())
    }

    /// Output fields, as `inputs`.
    #[getter]
    fn outputs(&self) -> Vec<(String, u32, bool, u32, u32)> {
        fields(self.live.outputs())
    }

    /// Evaluate columns: one `uint64` array per input field (packing
    /// order), all of one length; one array per output field back.
    fn eval_columns<'py>(
        &self,
        py: Python<'py>,
        cols: Vec<PyReadonlyArray1<'py, u64>>,
    ) -> PyResult<Vec<Bound<'py, PyArray1<u64>>>> {
        let slices: Vec<&[u64]> = cols
            .iter()
            .map(|c| c.as_slice().map_err(value_err))
            .collect::<PyResult<_>>()?;
        let mut outs = vec![Vec::new(); self.live.outputs().len()];
        py.detach(|| self.live.eval_columns(&slices, &mut outs))
            .map_err(vector_err)?;
        Ok(outs.into_iter().map(|o| o.into_pyarray(py)).collect())
    }

    /// Whether each stimulus (columns as for `eval_columns`) is legal: in
    /// width and in the unit's domain.
    fn valid_columns<'py>(
        &self,
        py: Python<'py>,
        cols: Vec<PyReadonlyArray1<'py, u64>>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let slices: Vec<&[u64]> = cols
            .iter()
            .map(|c| c.as_slice().map_err(value_err))
            .collect::<PyResult<_>>()?;
        if slices.len() != self.live.inputs().len() {
            return Err(value_err(format!(
                "{} input columns for {} input fields",
                slices.len(),
                self.live.inputs().len()
            )));
        }
        let n = slices.first().map_or(0, |c| c.len());
        if slices.iter().any(|c| c.len() != n) {
            return Err(value_err("input columns differ in length"));
        }
        let v: Vec<bool> = py.detach(|| {
            (0..n)
                .map(|i| {
                    let x: Vec<u64> = slices.iter().map(|c| c[i]).collect();
                    self.live.valid(&x)
                })
                .collect()
        });
        Ok(v.into_pyarray(py))
    }

    /// `n` stimuli from the unit's constrained-random generator (seeds
    /// `seed`, `seed + 1`, ...), as one array per input field.
    fn random<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
    ) -> PyResult<Vec<Bound<'py, PyArray1<u64>>>> {
        let k = self.live.inputs().len();
        let mut cols = vec![Vec::with_capacity(n); k];
        for i in 0..n {
            for (c, v) in cols
                .iter_mut()
                .zip(self.live.random(seed.wrapping_add(i as u64)))
            {
                c.push(v);
            }
        }
        Ok(cols.into_iter().map(|c| c.into_pyarray(py)).collect())
    }
}

fn fields(f: &[cube3_vectors::manifest::FieldSpec]) -> Vec<(String, u32, bool, u32, u32)> {
    f.iter()
        .map(|f| (f.name.clone(), f.width, f.signed, f.frac_bits, f.lsb))
        .collect()
}

/// The registry's unit names.
#[pyfunction]
fn units() -> Vec<&'static str> {
    cube3_vectors::registry::UNITS
        .iter()
        .map(|u| u.name)
        .collect()
}

/// A unit's default parameters as JSON.
#[pyfunction]
fn default_params_json(unit: &str) -> PyResult<String> {
    Ok(Live::default_params(unit).map_err(vector_err)?.to_string())
}

/// A vector set: `(manifest_json, stim_columns, expect_columns)`, the hex
/// files read and validated against the manifest.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn read_vectors<'py>(
    py: Python<'py>,
    manifest: PathBuf,
) -> PyResult<(
    String,
    Vec<Bound<'py, PyArray1<u64>>>,
    Vec<Bound<'py, PyArray1<u64>>>,
)> {
    let m = Manifest::read(&manifest).map_err(vector_err)?;
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let columns = |spec: &cube3_vectors::manifest::FileSpec| -> PyResult<Vec<Vec<u64>>> {
        let words = read_hex(&dir.join(&spec.file), spec, m.count).map_err(vector_err)?;
        let mut cols = vec![Vec::with_capacity(words.len()); spec.fields.len()];
        for w in &words {
            for (c, v) in cols.iter_mut().zip(spec.unpack(w)) {
                c.push(v);
            }
        }
        Ok(cols)
    };
    let stim = columns(&m.stim)?;
    let expect = columns(&m.expect)?;
    let json = serde_json::to_string(&m).map_err(value_err)?;
    Ok((
        json,
        stim.into_iter().map(|c| c.into_pyarray(py)).collect(),
        expect.into_iter().map(|c| c.into_pyarray(py)).collect(),
    ))
}

/// Render a scene (a TOML path, or None for the built-in one) with a model:
/// `(image (H, W, 3) float64 in [0, 1], report_json)`. `volume` replaces
/// the scene's volume (any file `cube3 render --volume` reads), `rotate`
/// its view angles in degrees, `eye_distance` makes it a perspective view.
#[pyfunction]
#[pyo3(signature = (scene=None, model="rtl", volume=None, rotate=None, eye_distance=None, skip=true))]
fn render<'py>(
    py: Python<'py>,
    scene: Option<PathBuf>,
    model: &str,
    volume: Option<PathBuf>,
    rotate: Option<[f64; 3]>,
    eye_distance: Option<f64>,
    skip: bool,
) -> PyResult<(Bound<'py, PyArray3<f64>>, String)> {
    use cube3_core::scene::{Scene, VolumeSource};
    let mut s = match &scene {
        Some(p) => Scene::load(p).map_err(value_err)?,
        None => Scene::builtin_default(),
    };
    if let Some(v) = &volume {
        s.volume = VolumeSource::from_path(v).map_err(value_err)?;
    }
    if let Some(r) = rotate {
        if r.iter().any(|x| !x.is_finite()) {
            return Err(value_err(format!("rotate = {r:?}: angles must be finite")));
        }
        s.rotate = r;
    }
    if let Some(l) = eye_distance {
        if l.is_nan() || l <= 0.0 {
            return Err(value_err(format!(
                "eye_distance = {l}: allowed a positive number of voxels, or inf"
            )));
        }
        s.eye_distance = l.is_finite().then_some(l);
    }
    if s.frames.is_some() {
        return Err(value_err(
            "the scene is a time series: render its frames one scene at a time",
        ));
    }
    let model = cube3_sim::Model::parse(model).map_err(value_err)?;
    let r = py
        .detach(|| -> Result<_, String> {
            let vol = s.volume.load().map_err(|e| e.to_string())?;
            cube3_sim::render(&s, &vol, model, &cube3_sim::RenderOptions::with_skip(skip))
                .map_err(|e| e.to_string())
        })
        .map_err(value_err)?;
    let (w, h) = (r.image.width, r.image.height);
    let flat: Vec<f64> = r.image.data.iter().flatten().copied().collect();
    let img = numpy::ndarray::Array3::from_shape_vec((h, w, 3), flat).map_err(value_err)?;
    let report = serde_json::to_string(&r.report).map_err(value_err)?;
    Ok((img.into_pyarray(py), report))
}

/// The library's version.
#[pyfunction]
fn version() -> String {
    cube3_vectors::tool_version()
}

#[pymodule]
fn _cube3(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Unit>()?;
    m.add_function(wrap_pyfunction!(units, m)?)?;
    m.add_function(wrap_pyfunction!(default_params_json, m)?)?;
    m.add_function(wrap_pyfunction!(read_vectors, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
