//! Vector sets: the manifest (JSON) and the `$readmemh` stimulus / expect
//! files, written atomically and read back with validation.
//!
//! File contract (docs/vectors.md): one vector per line, all fields of a
//! vector packed into one word MSB-first in port order, a fixed number of hex
//! digits per line, `//` header comments naming the field map, a trailing
//! newline, no `_` or `#`.

use crate::word::Word;
use crate::VectorError;
use cube3_rtl::port::PortField;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One field of a packed word, as recorded in the manifest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FieldSpec {
    /// Port name.
    pub name: String,
    /// Width in bits.
    pub width: u32,
    /// Two's complement when true.
    pub signed: bool,
    /// Bit offset of the field's LSB in the word.
    pub lsb: u32,
    /// The field's value is its raw integer / 2^frac_bits.
    pub frac_bits: u32,
}

/// Layout of one hex file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileSpec {
    /// File name, relative to the manifest's directory.
    pub file: String,
    /// Bits per word (sum of the field widths).
    pub word_bits: u32,
    /// Hex digits per line: `ceil(word_bits / 4)`.
    pub hex_digits: usize,
    /// Fields, MSB first (port order).
    pub fields: Vec<FieldSpec>,
}

impl FileSpec {
    /// Lay out `ports` MSB-first into one word.
    pub fn layout(file: String, ports: &[PortField]) -> FileSpec {
        let word_bits: u32 = ports.iter().map(|p| p.width).sum();
        let mut lsb = word_bits;
        let fields = ports
            .iter()
            .map(|p| {
                lsb -= p.width;
                FieldSpec {
                    name: p.name.to_string(),
                    width: p.width,
                    signed: p.signed,
                    lsb,
                    frac_bits: p.frac_bits,
                }
            })
            .collect();
        FileSpec {
            file,
            word_bits,
            hex_digits: Word::hex_digits(word_bits),
            fields,
        }
    }

    /// Pack one vector's field values (raw bit patterns, port order).
    pub fn pack(&self, values: &[u64]) -> Result<Word, VectorError> {
        if values.len() != self.fields.len() {
            return Err(VectorError::Layout(format!(
                "{} values for {} fields of {}",
                values.len(),
                self.fields.len(),
                self.file
            )));
        }
        let mut w = Word::zero(self.word_bits);
        for (f, &v) in self.fields.iter().zip(values) {
            w.set(f.lsb, f.width, v).map_err(|e| {
                VectorError::Layout(format!("field {} of {}: {e}", f.name, self.file))
            })?;
        }
        Ok(w)
    }

    /// Field values (raw bit patterns) of a word.
    pub fn unpack(&self, w: &Word) -> Vec<u64> {
        self.fields.iter().map(|f| w.get(f.lsb, f.width)).collect()
    }

    /// The `//` header lines naming the field map.
    /// The header never contains `_` or `#` (some `$readmemh` readers and
    /// scripts treat them specially even in comments).
    fn header(&self, what: &str, title: &str, count: usize) -> String {
        let title = title.replace(['_', '#'], " ");
        let map: Vec<String> = self
            .fields
            .iter()
            .map(|f| {
                let s = if f.signed { "s" } else { "u" };
                let name = f.name.replace(['_', '#'], "-");
                format!(
                    "{}[{}:{}]{}{}.{}",
                    name,
                    f.lsb + f.width - 1,
                    f.lsb,
                    s,
                    f.width - f.frac_bits.min(f.width),
                    f.frac_bits
                )
            })
            .collect();
        format!(
            "// cube3 {what}: {title}, {count} vectors, {} bits, {} hex digits per line\n// fields MSB first (name[msb:lsb] u|s int.frac): {}\n",
            self.word_bits,
            self.hex_digits,
            map.join(" ")
        )
    }
}

/// A named, contiguous range of vectors.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassSpec {
    /// Class name: `corner`, `worst-case`, `random`, `exhaustive`, `scene`.
    pub name: String,
    /// Index of its first vector.
    pub first: usize,
    /// Number of vectors.
    pub count: usize,
}

/// Per-stage counts of what rounding did, for one class.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StageCoverage {
    /// Roundings evaluated.
    pub roundings: u64,
    /// Roundings that dropped a non-zero remainder.
    pub inexact: u64,
    /// Exact ties (remainder one half LSB).
    pub ties: u64,
    /// Rounded up (towards +∞) from the truncated value.
    pub rounded_up: u64,
    /// Results that overflowed the stage format (saturated or wrapped).
    pub overflow: u64,
}

/// The manifest of one vector set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Unit name (`trilin`, …).
    pub unit: String,
    /// Set name: unit and parameters, e.g. `trilin_v16_w8_g4_hu`.
    pub name: String,
    /// Tool and version that wrote the set.
    pub version: String,
    /// The unit's parameters.
    pub params: serde_json::Value,
    /// Seed of the random class.
    pub seed: u64,
    /// Number of vectors.
    pub count: usize,
    /// Worst-case |output − exact| in output LSBs, per output field with a
    /// float twin (0 for exact units).
    pub bound_lsb: BTreeMap<String, f64>,
    /// The bound as a formula in the parameters.
    pub bound_formula: String,
    /// Vector classes in file order.
    pub classes: Vec<ClassSpec>,
    /// Stimulus file.
    pub stim: FileSpec,
    /// Expected-response file.
    pub expect: FileSpec,
    /// Coverage: class → stage → counts.
    pub coverage: BTreeMap<String, BTreeMap<String, StageCoverage>>,
    /// Tables a unit's Verilog loads with `$readmemh` (e.g. CLASSIFY's LUT):
    /// same hex format, one entry a line, in address order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tables: Vec<TableSpec>,
    /// Clock cycles from a stimulus to its response, where the set is for
    /// the pipelined wrapper `U_pipe #(STAGES = K)` (`cube3 harness
    /// --stages K`: K); absent for the combinational reference (0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<u32>,
}

/// A table file of a vector set.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TableSpec {
    /// Table name; the Verilog parameter `<NAME>_FILE` names the file.
    pub name: String,
    /// Layout of one entry.
    pub spec: FileSpec,
    /// Entries.
    pub count: usize,
}

impl Manifest {
    /// File name of a manifest for `unit`.
    pub fn file_name(unit: &str) -> String {
        format!("{unit}.manifest.json")
    }

    /// Read and validate a manifest file.
    pub fn read(path: &Path) -> Result<Manifest, VectorError> {
        let text = std::fs::read_to_string(path).map_err(|e| VectorError::io(path, e))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| VectorError::Format {
            path: path.to_path_buf(),
            line: e.line(),
            msg: e.to_string(),
        })?;
        for spec in [&m.stim, &m.expect] {
            let sum: u32 = spec.fields.iter().map(|f| f.width).sum();
            if sum != spec.word_bits || spec.hex_digits != Word::hex_digits(spec.word_bits) {
                return Err(VectorError::Format {
                    path: path.to_path_buf(),
                    line: 0,
                    msg: format!(
                        "{}: field widths add to {sum} bits, word_bits says {}",
                        spec.file, spec.word_bits
                    ),
                });
            }
        }
        let classes: usize = m.classes.iter().map(|c| c.count).sum();
        if classes != m.count {
            return Err(VectorError::Format {
                path: path.to_path_buf(),
                line: 0,
                msg: format!("classes hold {classes} vectors, count says {}", m.count),
            });
        }
        Ok(m)
    }

    /// The class of vector `index`.
    pub fn class_of(&self, index: usize) -> &str {
        self.classes
            .iter()
            .find(|c| index >= c.first && index < c.first + c.count)
            .map(|c| c.name.as_str())
            .unwrap_or("?")
    }
}

/// Read a hex file laid out as `spec`: exactly `count` vectors expected.
/// Comment lines (`//`) and blank lines are skipped; anything else that is
/// not a word of exactly `hex_digits` digits is an error naming the line.
pub fn read_hex(path: &Path, spec: &FileSpec, count: usize) -> Result<Vec<Word>, VectorError> {
    let text = std::fs::read_to_string(path).map_err(|e| VectorError::io(path, e))?;
    let mut words = Vec::with_capacity(count);
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with("//") {
            continue;
        }
        let w = Word::from_hex(line, spec.word_bits).map_err(|msg| VectorError::Format {
            path: path.to_path_buf(),
            line: n + 1,
            msg: format!("malformed vector {:?}: {msg}", truncate(line, 60)),
        })?;
        words.push(w);
    }
    if words.len() != count {
        return Err(VectorError::Count {
            path: path.to_path_buf(),
            found: words.len(),
            expected: count,
        });
    }
    Ok(words)
}

fn truncate(s: &str, n: usize) -> &str {
    match s.char_indices().nth(n) {
        Some((i, _)) => &s[..i],
        None => s,
    }
}

/// A complete vector set in memory, ready to write.
#[derive(Debug, Clone)]
pub struct VectorSet {
    /// The manifest (file names relative to the output directory).
    pub manifest: Manifest,
    /// Table contents, one per `manifest.tables` entry: field values per entry.
    pub tables: Vec<Vec<Vec<u64>>>,
    /// Stimulus field values, one row per vector.
    pub stim: Vec<Vec<u64>>,
    /// Expected field values, one row per vector.
    pub expect: Vec<Vec<u64>>,
}

impl VectorSet {
    fn hex_text(
        spec: &FileSpec,
        what: &str,
        title: &str,
        rows: &[Vec<u64>],
    ) -> Result<String, VectorError> {
        let mut s = spec.header(what, title, rows.len());
        s.reserve(rows.len() * (spec.hex_digits + 1));
        for r in rows {
            s.push_str(&spec.pack(r)?.to_hex());
            s.push('\n');
        }
        Ok(s)
    }

    /// Write `DIR/<unit>.stim.hex`, `DIR/<unit>.expect.hex` and
    /// `DIR/<unit>.manifest.json`. All three are written to temporary files
    /// in `DIR` first and renamed into place only when all are complete, so
    /// an error leaves no partial file. Returns the manifest's path.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, VectorError> {
        let m = &self.manifest;
        let stim = Self::hex_text(&m.stim, "stimulus", &m.name, &self.stim)?;
        let expect = Self::hex_text(&m.expect, "expected", &m.name, &self.expect)?;
        let mut json =
            serde_json::to_string_pretty(m).map_err(|e| VectorError::Layout(e.to_string()))?;
        json.push('\n');
        std::fs::create_dir_all(dir).map_err(|e| VectorError::io(dir, e))?;
        let mut files = vec![(m.stim.file.clone(), stim), (m.expect.file.clone(), expect)];
        for (t, rows) in m.tables.iter().zip(&self.tables) {
            files.push((
                t.spec.file.clone(),
                Self::hex_text(&t.spec, &format!("{} table", t.name), &m.name, rows)?,
            ));
        }
        files.push((Manifest::file_name(&m.unit), json));
        write_all_atomic(dir, &files)?;
        Ok(dir.join(Manifest::file_name(&m.unit)))
    }
}

/// Write several files into `dir` so that either all appear complete or none
/// is touched: each goes to a temporary file first; renames happen last.
pub fn write_all_atomic(dir: &Path, files: &[(String, String)]) -> Result<(), VectorError> {
    use std::io::Write;
    let mut temps = Vec::new();
    for (name, text) in files {
        let mut t = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(|e| VectorError::io(dir, e))?;
        t.write_all(text.as_bytes())
            .map_err(|e| VectorError::io(t.path(), e))?;
        t.as_file()
            .sync_all()
            .map_err(|e| VectorError::io(t.path(), e))?;
        cube3_core::readable(t.as_file()).map_err(|e| VectorError::io(t.path(), e))?;
        temps.push((t, dir.join(name)));
    }
    for (t, dest) in temps {
        t.persist(&dest)
            .map_err(|e| VectorError::io(&dest, e.error))?;
    }
    Ok(())
}

/// Add one rounding's event to the coverage of `stage`.
pub fn count_event(
    cov: &mut std::collections::BTreeMap<String, StageCoverage>,
    stage: &str,
    ev: &cube3_rtl::fx::QuantEvent,
) {
    let c = cov.entry(stage.to_string()).or_default();
    c.roundings += 1;
    c.inexact += ev.inexact as u64;
    c.ties += ev.tie as u64;
    c.rounded_up += ev.rounded_up as u64;
    c.overflow += ev.overflow as u64;
}
