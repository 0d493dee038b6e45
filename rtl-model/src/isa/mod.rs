//! The one instruction-set choice of the bit-exact model.
//!
//! Every kernel with an optimized build (the frame's row loops, the
//! transpose, block bits, TRILIN's row kernel) runs either its plain-Rust
//! reference or a build for the CPU's vector extensions. The choice is made
//! once per process by [`Isa::detect`]: the best level this CPU has, lowered
//! by the environment variable `CUBE3_ISA` (`scalar` or `avx2`), and is
//! passed down as a value ([`crate::frame::FrameOptions::isa`], the `isa`
//! argument of [`crate::trilin::Trilin::eval_row`]). An AVX2 kernel takes an
//! [`Avx2`] token, which only [`Avx2::new`] makes, after checking the CPU:
//! safe code cannot reach an AVX2 kernel on a CPU without it.
//!
//! Both builds perform the same integer operations, so they give the same
//! bits; `tests/tests/isa.rs` runs every kernel at every level this CPU
//! offers on biased inputs and compares it with the reference (dav1d's
//! checkasm), and `sim/benches/kernels.rs` times each kernel at each level.
//! All intrinsics live in [`x86`].

use std::sync::OnceLock;

#[cfg(target_arch = "x86_64")]
pub mod x86;

/// An instruction-set level of the optimized kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// The plain-Rust reference build (the target's baseline: SSE2 on x86-64).
    Scalar,
    /// x86-64 with AVX2, BMI1, BMI2, LZCNT and POPCNT (256-bit integer lanes,
    /// unsigned 16/32-bit min/max, bit scans).
    Avx2,
}

/// An error choosing an instruction set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IsaError {
    /// A name that is not a level.
    #[error("CUBE3_ISA = {0:?} is not known: allowed scalar, avx2")]
    Unknown(String),
    /// A level this CPU cannot run.
    #[error("CUBE3_ISA = {0:?} asks for a level this CPU lacks: available {1}")]
    Unavailable(String, String),
}

impl Isa {
    /// Every level, lowest first.
    pub const ALL: [Isa; 2] = [Isa::Scalar, Isa::Avx2];

    /// The level's name (`scalar`, `avx2`), as `CUBE3_ISA` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Avx2 => "avx2",
        }
    }

    /// Whether this CPU runs the level.
    pub fn supported(self) -> bool {
        match self {
            Isa::Scalar => true,
            Isa::Avx2 => Avx2::new().is_some(),
        }
    }

    /// The levels this CPU runs, lowest first.
    pub fn available() -> Vec<Isa> {
        Isa::ALL.into_iter().filter(|i| i.supported()).collect()
    }

    /// The best level this CPU runs.
    pub fn best() -> Isa {
        *Isa::available().last().unwrap_or(&Isa::Scalar)
    }

    /// Parse a level's name, checking that this CPU runs it.
    pub fn parse(s: &str) -> Result<Isa, IsaError> {
        let isa = Isa::ALL
            .into_iter()
            .find(|i| i.name() == s.trim().to_ascii_lowercase())
            .ok_or_else(|| IsaError::Unknown(s.to_string()))?;
        if !isa.supported() {
            let names: Vec<&str> = Isa::available().iter().map(|i| i.name()).collect();
            return Err(IsaError::Unavailable(s.to_string(), names.join(", ")));
        }
        Ok(isa)
    }

    /// The level `CUBE3_ISA` asks for (unset or empty: [`Isa::best`]).
    pub fn from_env() -> Result<Isa, IsaError> {
        match std::env::var("CUBE3_ISA") {
            Ok(s) if !s.trim().is_empty() => Isa::parse(&s),
            _ => Ok(Isa::best()),
        }
    }

    /// The process's level, chosen once: [`Isa::from_env`], or
    /// [`Isa::best`] when `CUBE3_ISA` is not valid here (the `cube3` binary
    /// calls [`Isa::from_env`] first and reports that as an error).
    pub fn detect() -> Isa {
        static CHOSEN: OnceLock<Isa> = OnceLock::new();
        *CHOSEN.get_or_init(|| Isa::from_env().unwrap_or_else(|_| Isa::best()))
    }

    /// The AVX2 token when this level is AVX2 and the CPU has it.
    #[inline]
    pub fn avx2(self) -> Option<Avx2> {
        match self {
            Isa::Avx2 => Avx2::new(),
            Isa::Scalar => None,
        }
    }
}

impl Default for Isa {
    /// [`Isa::detect`].
    fn default() -> Isa {
        Isa::detect()
    }
}

impl std::fmt::Display for Isa {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Proof that this CPU has the [`Isa::Avx2`] features: made only by
/// [`Avx2::new`], which checks them. Every AVX2 kernel takes one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Avx2 {
    _checked: (),
}

impl Avx2 {
    /// The token, when the CPU has AVX2, BMI1, BMI2, LZCNT and POPCNT
    /// (the detection is cached by the standard library).
    #[inline]
    pub fn new() -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        {
            let has = std::is_x86_feature_detected!("avx2")
                && std::is_x86_feature_detected!("bmi1")
                && std::is_x86_feature_detected!("bmi2")
                && std::is_x86_feature_detected!("lzcnt")
                && std::is_x86_feature_detected!("popcnt");
            has.then_some(Avx2 { _checked: () })
        }
        #[cfg(not(target_arch = "x86_64"))]
        None
    }
}
