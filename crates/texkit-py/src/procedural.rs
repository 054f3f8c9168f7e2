//! Procedural textures: noise and solid textures at points.

use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use texkit::glam::Vec3;
use texkit::procedural::noise::Noise;
use texkit::procedural::solid::Solid;

use crate::arrays::{rgba_array, row, rows, rows_of};
use crate::errors::{err, guard, value_error};

/// The noise field of `kind` (perlin1985, improved, fbm, turbulence) and
/// `seed` (None: Perlin's permutation, or seed 0 for perlin1985).
fn field(kind: &str, seed: Option<u64>) -> PyResult<Noise> {
    Ok(match (kind, seed) {
        ("perlin1985", s) => Noise::classic(s.unwrap_or(0)),
        ("improved" | "fbm" | "turbulence", Some(s)) => Noise::seeded(s),
        ("improved" | "fbm" | "turbulence", None) => Noise::improved(),
        (other, _) => {
            return Err(value_error(format!(
                "unknown noise '{other}'; expected one of: perlin1985, improved, fbm, turbulence"
            )))
        }
    })
}

/// Noise at points (n, 3), f64: kind perlin1985, improved, fbm, turbulence.
#[pyfunction]
#[pyo3(signature = (points, kind, seed, octaves))]
pub(crate) fn noise<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    kind: &str,
    seed: Option<u64>,
    octaves: u32,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    guard(|| {
        let p = rows_of::<f64, 3>(&points)?;
        if !(1..=32).contains(&octaves) {
            return Err(value_error(format!("octaves {octaves}; expected 1 to 32")));
        }
        let n = field(kind, seed)?;
        let mut out = vec![0.0; p.len()];
        crate::pool::detach(py, || match kind {
            // The batch lanes, the same bits as a point at a time.
            "fbm" => n.fbm_many_f64(p, &mut out, octaves, 2.0, 0.5),
            "turbulence" => n.turbulence_many_f64(p, &mut out, octaves),
            _ => n.noise3_many_f64(p, &mut out),
        })
        .map_err(err)?;
        Ok(out.into_pyarray(py))
    })
}

/// Noise at points (n, 3) in f32 arithmetic, eight points at a time
/// (`Noise::noise3_many`, within 2e-6 of the f64 value): kind perlin1985
/// or improved.
#[pyfunction]
#[pyo3(signature = (points, kind, seed))]
pub(crate) fn noise_f32<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    kind: &str,
    seed: Option<u64>,
) -> PyResult<Bound<'py, numpy::PyArray1<f32>>> {
    guard(|| {
        let p = rows_of::<f32, 3>(&points)?;
        if !matches!(kind, "perlin1985" | "improved") {
            return Err(value_error(format!(
                "noise '{kind}' in f32; expected one of: perlin1985, improved"
            )));
        }
        let n = field(kind, seed)?;
        let mut out = vec![0f32; p.len()];
        crate::pool::detach(py, || n.noise3_many(p, &mut out)).map_err(err)?;
        Ok(out.into_pyarray(py))
    })
}

/// A solid texture (TOML keys of a scene file's `base_color = { solid = ... }`)
/// at points (n, 3): (n, 4) linear RGBA.
#[pyfunction]
pub(crate) fn solid<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    toml: &str,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    guard(|| {
        let s = Solid::from_toml(toml).map_err(err)?;
        let flat = rows::<f32, 3>(&points)?;
        let p: Vec<[f32; 3]> = (0..flat.len() / 3).map(|i| row(flat, i)).collect();
        rgba_array(py, p.len(), move |out| {
            for (o, q) in out.iter_mut().zip(p) {
                *o = s.eval_rgba(Vec3::from_array(q)).into();
            }
            Ok(())
        })
    })
}
