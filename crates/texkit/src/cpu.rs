//! Which form of the kernels runs in this process: the eight-lane AVX2 and
//! FMA forms or the portable scalar definitions, decided once from the CPU
//! and `TEXKIT_SIMD` (`auto` by default, or `off`). Every SIMD form in the
//! crate asks here (colour encoding, the pyramid build, the texture
//! kernels, depth, procedural batches), so this sits on the ground of the
//! module order, below `color`.

use std::fmt;
use std::sync::OnceLock;

use crate::error::{Error, Result};

/// The environment variable that chooses the path: `auto` (the default:
/// the widest form the CPU has) or `off` (the portable path).
pub const SIMD_ENV: &str = "TEXKIT_SIMD";

/// Which form of the lookup filters runs in this process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SimdPath {
    /// The eight-lane forms, on x86-64 with AVX2 and FMA.
    Avx2Fma,
    /// The scalar definitions, one lookup at a time.
    Portable(PortableReason),
}

/// Why the portable path runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PortableReason {
    /// `TEXKIT_SIMD=off`.
    Disabled,
    /// An x86-64 CPU without AVX2 and FMA.
    NoAvx2Fma,
    /// Not x86-64 (no lane form yet: NEON may follow).
    OtherArch,
}

impl fmt::Display for SimdPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SimdPath::Avx2Fma => "avx2+fma",
            SimdPath::Portable(PortableReason::Disabled) => "portable (TEXKIT_SIMD=off)",
            SimdPath::Portable(PortableReason::NoAvx2Fma) => "portable (CPU without AVX2 and FMA)",
            SimdPath::Portable(PortableReason::OtherArch) => "portable (no SIMD form for this CPU)",
        })
    }
}

/// Whether `TEXKIT_SIMD` asks for the portable path: `Ok(true)` for `off`,
/// `Ok(false)` for `auto`, unset or empty, an error naming the valid values
/// otherwise.
pub fn simd_disabled_by_env() -> Result<bool> {
    match std::env::var_os(SIMD_ENV) {
        None => Ok(false),
        Some(v) => match v.to_str().map(str::trim) {
            Some("" | "auto") => Ok(false),
            Some("off") => Ok(true),
            _ => Err(Error::invalid(
                "setting",
                format!(
                    "{SIMD_ENV}={} is not understood; expected one of: auto, off",
                    crate::error::printable(&v.to_string_lossy())
                ),
            )),
        },
    }
}

/// The path lookups take in this process, decided once: `TEXKIT_SIMD`
/// (an unknown value counts as `auto`; the CLI refuses it), then the CPU.
#[must_use]
pub fn simd_path() -> SimdPath {
    static PATH: OnceLock<SimdPath> = OnceLock::new();
    *PATH.get_or_init(|| {
        if simd_disabled_by_env().unwrap_or(false) {
            return SimdPath::Portable(PortableReason::Disabled);
        }
        detected()
    })
}

/// Whether AVX2 code may run: the CPU has it and `TEXKIT_SIMD` is not
/// `off`. Every AVX2 form in the crate (noise, the depth test, the box
/// pyramid, the renderer's run masks) asks this, so `TEXKIT_SIMD=off`
/// runs every scalar reference.
#[cfg(target_arch = "x86_64")]
#[must_use]
pub(crate) fn avx2_allowed() -> bool {
    static ALLOWED: OnceLock<bool> = OnceLock::new();
    *ALLOWED.get_or_init(|| {
        simd_path() != SimdPath::Portable(PortableReason::Disabled)
            && is_x86_feature_detected!("avx2")
    })
}

/// The widest path the CPU has.
fn detected() -> SimdPath {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            SimdPath::Avx2Fma
        } else {
            SimdPath::Portable(PortableReason::NoAvx2Fma)
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        SimdPath::Portable(PortableReason::OtherArch)
    }
}
