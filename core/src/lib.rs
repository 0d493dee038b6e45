//! cube3-core: what the rtl model, the golden models and the tools share —
//! volumes, scenes, view geometry, images — so the geometry lives in one
//! place.
//!
//! | module | what |
//! |---|---|
//! | [`volume`] | voxel grids, built-in data sets, raw and NIfTI-1/2 readers |
//! | [`scene`] | the TOML scene file |
//! | [`view`] | view direction, major axis, shear, base plane, warp matrix |
//! | [`gradient`] | ABC gradient stencil geometry: differences → object-space gradient |
//! | [`image`] | RGB images, PNG output, the paper's error measure |
#![deny(missing_docs)]

pub mod dicom;
pub mod formats;
pub mod gradient;
pub mod image;
pub mod perspective;
pub mod scene;
pub mod view;
pub mod volume;

use std::path::{Path, PathBuf};

/// Ask for `d[from..from + len]` (clipped to `d`) to be brought into the
/// cache ahead of its use (x86-64: `prefetcht0` per cache line; nothing
/// elsewhere). It reads no value into the program, so no result changes.
#[inline(always)]
pub fn prefetch<T>(d: &[T], from: i64, len: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let Ok(from) = usize::try_from(from) else {
            return;
        };
        let end = from.saturating_add(len).min(d.len());
        let step = (64 / std::mem::size_of::<T>().max(1)).max(1);
        let mut i = from;
        while i < end {
            // SAFETY: `i < d.len()`, so the pointer is inside `d`; a
            // prefetch neither reads into the program nor faults.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(d.as_ptr().add(i) as *const i8) };
            i += step;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (d, from, len);
}

/// Errors of the shared layer; each names the file or key at fault.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A volume is malformed or out of range.
    #[error("volume: {0}")]
    Volume(String),
    /// A scene file is malformed or has a bad value.
    #[error("scene {path}: {msg}")]
    Scene {
        /// The scene file.
        path: String,
        /// What is wrong, naming the key.
        msg: String,
    },
    /// A view is degenerate (NaN angle, …).
    #[error("view: {0}")]
    View(String),
    /// An image problem.
    #[error("image: {0}")]
    Image(String),
}

impl CoreError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        CoreError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Write `bytes` to `path` atomically: a temporary file in the same
/// directory, renamed into place when complete.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CoreError> {
    use std::io::Write;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| CoreError::io(dir, e))?;
    let mut t = tempfile::Builder::new()
        .prefix(".cube3.")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| CoreError::io(dir, e))?;
    t.write_all(bytes).map_err(|e| CoreError::io(path, e))?;
    readable(t.as_file()).map_err(|e| CoreError::io(path, e))?;
    t.persist(path).map_err(|e| CoreError::io(path, e.error))?;
    Ok(())
}

/// Give a finished output file the usual `rw-r--r--` mode (temporary files
/// are created owner-only).
pub fn readable(f: &std::fs::File) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        f.set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    #[cfg(not(unix))]
    let _ = f;
    Ok(())
}

/// Bytes of memory the system can give this process now (`MemAvailable` of
/// `/proc/meminfo`), or `None` where that is not known. The environment
/// variable `CUBE3_MEMORY_AVAILABLE` (bytes, or with a `K`, `M` or `G`
/// suffix) overrides it: to plan for a smaller machine, and for tests.
pub fn available_memory() -> Option<u64> {
    if let Ok(v) = std::env::var("CUBE3_MEMORY_AVAILABLE") {
        let v = v.trim();
        let (num, mul) = match v.chars().last() {
            Some('K' | 'k') => (&v[..v.len() - 1], 1u64 << 10),
            Some('M' | 'm') => (&v[..v.len() - 1], 1 << 20),
            Some('G' | 'g') => (&v[..v.len() - 1], 1 << 30),
            _ => (v, 1),
        };
        if let Ok(n) = num.trim().parse::<u64>() {
            return Some(n.saturating_mul(mul));
        }
    }
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))
        .and_then(|v| v.trim().strip_suffix("kB"))
        .and_then(|v| v.trim().parse::<u64>().ok())
        .map(|kb| kb * 1024)
}
