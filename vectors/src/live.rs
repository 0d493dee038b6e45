//! A unit as a live reference model: what the C ABI (`cube3-ffi`, and the
//! SystemVerilog DPI-C functions on it) and the Python module (`cube3-py`)
//! call from inside a testbench.
//!
//! A [`Live`] unit is one registry unit at one parameter set. Its inputs and
//! outputs are the manifest's fields (names, widths, packing order), so a
//! vector file's decoded stimulus evaluates to its expect file. Parameters
//! are the manifest's `params` keys; missing keys take the defaults of
//! `cube3 vectors --unit U` ([`Live::default_params`]). Every input is
//! checked before the model runs: a field value wider than its port, or a
//! stimulus outside the unit's domain, is an error naming the field, never a
//! panic or a silently truncated value.

use crate::manifest::{FieldSpec, FileSpec};
use crate::rng::SplitMix64;
use crate::unit::UnitModel;
use crate::VectorError;
use cube3_rtl::fx::mask;

/// One unit at one parameter set, evaluated on raw port values.
pub struct Live {
    model: Box<dyn UnitModel>,
    params: serde_json::Value,
    /// The stimulus word's layout (as in a manifest: MSB-first, port order).
    pub stim: FileSpec,
    /// The expect word's layout.
    pub expect: FileSpec,
}

impl std::fmt::Debug for Live {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Live")
            .field("unit", &self.model.name())
            .field("params", &self.params)
            .finish()
    }
}

impl Live {
    /// The parameters `cube3 vectors --unit unit` uses without flags: every
    /// key the manifest's `params` has.
    pub fn default_params(unit: &str) -> Result<serde_json::Value, VectorError> {
        let info = crate::registry::find(unit)?;
        Ok((info.from_flags)(&crate::registry::Flags::default())?.params_json())
    }

    /// `unit` at `params` (an object of manifest `params` keys; missing keys
    /// take [`Live::default_params`], an unknown key is an error).
    pub fn new(unit: &str, params: &serde_json::Value) -> Result<Live, VectorError> {
        let info = crate::registry::find(unit)?;
        let optional = (info.from_flags)(&crate::registry::Flags::default())?.optional_params();
        let mut full = Live::default_params(unit)?;
        let obj = full
            .as_object_mut()
            .ok_or_else(|| VectorError::Layout(format!("{unit}: params are not an object")))?;
        match params {
            serde_json::Value::Null => {}
            serde_json::Value::Object(m) => {
                for (k, v) in m {
                    if !obj.contains_key(k) && !optional.contains(&k.as_str()) {
                        let known: Vec<&str> = obj
                            .keys()
                            .map(String::as_str)
                            .chain(optional.iter().copied())
                            .collect();
                        return Err(VectorError::Layout(format!(
                            "{unit}: unknown parameter {k:?}; its parameters are {}",
                            known.join(", ")
                        )));
                    }
                    obj.insert(k.clone(), v.clone());
                }
            }
            other => {
                return Err(VectorError::Layout(format!(
                    "{unit}: params must be an object of parameter names, not {other}"
                )))
            }
        }
        let model = crate::registry::from_manifest(unit, &full)?;
        let name = model.name();
        let stim = FileSpec::layout(format!("{name}.stim.hex"), &model.inputs());
        let expect = FileSpec::layout(format!("{name}.expect.hex"), &model.outputs());
        let params = model.params_json();
        Ok(Live {
            model,
            params,
            stim,
            expect,
        })
    }

    /// `unit` at the parameters of a JSON text (empty: the defaults).
    pub fn from_json(unit: &str, params: &str) -> Result<Live, VectorError> {
        let v: serde_json::Value = if params.trim().is_empty() {
            serde_json::Value::Null
        } else {
            serde_json::from_str(params)
                .map_err(|e| VectorError::Layout(format!("{unit}: params are not JSON: {e}")))?
        };
        Live::new(unit, &v)
    }

    /// The unit's name.
    pub fn unit(&self) -> &'static str {
        self.model.name()
    }

    /// The full parameter set (the manifest's `params`).
    pub fn params(&self) -> &serde_json::Value {
        &self.params
    }

    /// The model behind it.
    pub fn model(&self) -> &dyn UnitModel {
        self.model.as_ref()
    }

    /// Input fields in packing order.
    pub fn inputs(&self) -> &[FieldSpec] {
        &self.stim.fields
    }

    /// Output fields in packing order.
    pub fn outputs(&self) -> &[FieldSpec] {
        &self.expect.fields
    }

    /// Check one stimulus: one value per input field, each fitting its
    /// width, inside the unit's domain.
    pub fn check(&self, x: &[u64]) -> Result<(), VectorError> {
        if x.len() != self.stim.fields.len() {
            return Err(VectorError::Layout(format!(
                "{}: {} input values for its {} input fields",
                self.unit(),
                x.len(),
                self.stim.fields.len()
            )));
        }
        for (f, &v) in self.stim.fields.iter().zip(x) {
            if v & !mask(f.width) != 0 {
                return Err(VectorError::Layout(format!(
                    "{}: input {} = {v:#x} does not fit its {} bits",
                    self.unit(),
                    f.name,
                    f.width
                )));
            }
        }
        if !self.model.valid(x) {
            return Err(VectorError::Layout(format!(
                "{}: stimulus {} is outside the unit's domain (docs/vectors.md)",
                self.unit(),
                self.describe(x)
            )));
        }
        Ok(())
    }

    /// Whether a stimulus is a legal input (see [`Live::check`]).
    pub fn valid(&self, x: &[u64]) -> bool {
        self.check(x).is_ok()
    }

    /// `name=value` pairs of a stimulus, for messages.
    pub fn describe(&self, x: &[u64]) -> String {
        self.stim
            .fields
            .iter()
            .zip(x)
            .map(|(f, v)| format!("{}={v:#x}", f.name))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The outputs of one stimulus (raw bit patterns, packing order).
    pub fn eval(&self, x: &[u64]) -> Result<Vec<u64>, VectorError> {
        self.check(x)?;
        Ok(self.model.eval(x))
    }

    /// One stimulus from the unit's constrained-random generator (the
    /// random class of its vector sets) at `seed`.
    pub fn random(&self, seed: u64) -> Vec<u64> {
        let mut r = SplitMix64::new(seed);
        self.model.random(&mut r)
    }

    /// Words of 32 bits a packed stimulus takes (SystemVerilog's
    /// `svBitVecVal` array of an `input bit [N-1:0]`).
    pub fn stim_words32(&self) -> usize {
        self.stim.word_bits.div_ceil(32) as usize
    }

    /// Words of 32 bits a packed response takes.
    pub fn expect_words32(&self) -> usize {
        self.expect.word_bits.div_ceil(32) as usize
    }

    /// Unpack a stimulus word given as 32-bit chunks, least significant
    /// first (the `svBitVecVal` layout); bits above the word are ignored.
    pub fn unpack32(&self, words: &[u32]) -> Vec<u64> {
        self.stim
            .fields
            .iter()
            .map(|f| get_bits32(words, f.lsb, f.width))
            .collect()
    }

    /// Evaluate a packed stimulus (32-bit chunks, least significant first)
    /// into a packed response of [`Live::expect_words32`] chunks.
    pub fn eval_packed32(&self, input: &[u32], out: &mut [u32]) -> Result<(), VectorError> {
        if input.len() < self.stim_words32() || out.len() < self.expect_words32() {
            return Err(VectorError::Layout(format!(
                "{}: packed words of {} and {} bits need {} and {} 32-bit chunks",
                self.unit(),
                self.stim.word_bits,
                self.expect.word_bits,
                self.stim_words32(),
                self.expect_words32()
            )));
        }
        let y = self.eval(&self.unpack32(input))?;
        out[..self.expect_words32()].fill(0);
        for (f, v) in self.expect.fields.iter().zip(y) {
            set_bits32(out, f.lsb, f.width, v);
        }
        Ok(())
    }

    /// Evaluate columns: `inputs[k][i]` is field `k` of stimulus `i`;
    /// `outputs[k][i]` receives output field `k`. Runs on the rayon pool in
    /// chunks; the result does not depend on the thread count. The first
    /// bad stimulus (by index) is the error.
    pub fn eval_columns(
        &self,
        inputs: &[&[u64]],
        outputs: &mut [Vec<u64>],
    ) -> Result<(), VectorError> {
        use rayon::prelude::*;
        let nin = self.stim.fields.len();
        let nout = self.expect.fields.len();
        if inputs.len() != nin || outputs.len() != nout {
            return Err(VectorError::Layout(format!(
                "{}: {} input and {} output columns for {nin} input and {nout} output fields",
                self.unit(),
                inputs.len(),
                outputs.len()
            )));
        }
        let n = inputs.first().map_or(0, |c| c.len());
        if let Some((k, c)) = inputs.iter().enumerate().find(|(_, c)| c.len() != n) {
            return Err(VectorError::Layout(format!(
                "{}: input {} has {} values, input {} has {n}",
                self.unit(),
                self.stim.fields[k].name,
                c.len(),
                self.stim.fields[0].name
            )));
        }
        const CHUNK: usize = 4096;
        // Each output column, split into the chunks' ranges: every chunk
        // writes its own rows of every column.
        for o in outputs.iter_mut() {
            o.clear();
            o.resize(n, 0);
        }
        let mut parts: Vec<Vec<&mut [u64]>> = (0..n.div_ceil(CHUNK)).map(|_| Vec::new()).collect();
        for o in outputs.iter_mut() {
            for (c, piece) in o.chunks_mut(CHUNK).enumerate() {
                parts[c].push(piece);
            }
        }
        let err = parts
            .into_par_iter()
            .enumerate()
            .filter_map(|(c, mut cols)| {
                let lo = c * CHUNK;
                let mut x = vec![0u64; nin];
                let mut y = vec![0u64; nout];
                for i in 0..cols.first().map_or(0, |p| p.len()) {
                    for (k, col) in inputs.iter().enumerate() {
                        x[k] = col[lo + i];
                    }
                    if let Err(e) = self.check(&x) {
                        return Some((lo + i, e));
                    }
                    self.model.eval_into(&x, &mut y);
                    for (col, &v) in cols.iter_mut().zip(&y) {
                        col[i] = v;
                    }
                }
                None
            })
            .min_by_key(|(i, _)| *i);
        match err {
            Some((i, e)) => Err(VectorError::Layout(format!("stimulus {i}: {e}"))),
            None => Ok(()),
        }
    }

    /// An empty vector set of the unit at these parameters: its manifest
    /// (layouts, params, bound) and the tables its Verilog loads
    /// (`$readmemh`), for a live testbench's build directory.
    pub fn empty_set(&self) -> Result<crate::manifest::VectorSet, VectorError> {
        crate::unit::build_classes(self.model.as_ref(), Vec::new(), 0)
    }
}

/// Bits `lsb .. lsb + width` of a little-endian array of 32-bit chunks.
pub fn get_bits32(words: &[u32], lsb: u32, width: u32) -> u64 {
    let mut v = 0u64;
    for b in 0..width {
        let i = lsb + b;
        let w = words.get((i / 32) as usize).copied().unwrap_or(0);
        v |= (((w >> (i % 32)) & 1) as u64) << b;
    }
    v
}

/// Store `value` into bits `lsb .. lsb + width` of 32-bit chunks.
pub fn set_bits32(words: &mut [u32], lsb: u32, width: u32, value: u64) {
    for b in 0..width {
        let i = lsb + b;
        if let Some(w) = words.get_mut((i / 32) as usize) {
            let bit = 1u32 << (i % 32);
            if (value >> b) & 1 == 1 {
                *w |= bit;
            } else {
                *w &= !bit;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_merge_and_unknown_keys_are_refused() {
        let d = Live::default_params("trilin").unwrap();
        let l = Live::new("trilin", &serde_json::json!({"weight_bits": 6})).unwrap();
        assert_eq!(l.params()["weight_bits"], 6);
        assert_eq!(l.params()["voxel_bits"], d["voxel_bits"]);
        let e = Live::new("trilin", &serde_json::json!({"wieght_bits": 6})).unwrap_err();
        assert!(e.to_string().contains("wieght_bits"), "{e}");
        assert!(Live::new("nope", &serde_json::Value::Null).is_err());
        assert!(Live::from_json("trilin", "{bad").is_err());
    }

    #[test]
    fn every_unit_evaluates_its_own_vector_set() {
        for info in crate::registry::UNITS {
            let f = crate::registry::Flags::default();
            let set = info.generate(&f, 200, 7).unwrap();
            let l = Live::new(info.name, &set.manifest.params).unwrap();
            assert_eq!(l.stim, set.manifest.stim, "{}", info.name);
            assert_eq!(l.expect, set.manifest.expect, "{}", info.name);
            for (x, y) in set.stim.iter().zip(&set.expect) {
                assert_eq!(&l.eval(x).unwrap(), y, "{}", info.name);
                // Packed through 32-bit chunks, as DPI-C passes them.
                let mut w = vec![0u32; l.stim_words32()];
                for (f, &v) in l.stim.fields.iter().zip(x) {
                    set_bits32(&mut w, f.lsb, f.width, v);
                }
                let mut o = vec![0u32; l.expect_words32()];
                l.eval_packed32(&w, &mut o).unwrap();
                let got: Vec<u64> = l
                    .expect
                    .fields
                    .iter()
                    .map(|f| get_bits32(&o, f.lsb, f.width))
                    .collect();
                assert_eq!(&got, y, "{}", info.name);
            }
            // Columns give the same as one at a time.
            let cols: Vec<Vec<u64>> = (0..l.inputs().len())
                .map(|k| set.stim.iter().map(|x| x[k]).collect())
                .collect();
            let refs: Vec<&[u64]> = cols.iter().map(Vec::as_slice).collect();
            let mut outs = vec![Vec::new(); l.outputs().len()];
            l.eval_columns(&refs, &mut outs).unwrap();
            for (i, y) in set.expect.iter().enumerate() {
                for (k, &v) in y.iter().enumerate() {
                    assert_eq!(outs[k][i], v, "{}", info.name);
                }
            }
        }
    }

    #[test]
    fn bad_stimuli_are_errors_naming_the_field() {
        let l = Live::new("trilin", &serde_json::Value::Null).unwrap();
        let mut x = vec![0u64; l.inputs().len()];
        x[0] = 1 << 40;
        let e = l.eval(&x).unwrap_err().to_string();
        assert!(e.contains(&l.inputs()[0].name), "{e}");
        assert!(l.eval(&[0]).is_err());
        let cols = [&[0u64][..]];
        let mut outs = vec![Vec::new(); l.outputs().len()];
        assert!(l.eval_columns(&cols, &mut outs).is_err());
    }
}
