//! Diffuse environment lighting: the seed's "low-pass filtered" map, as
//! irradiance E(n) = integral of L(w) max(0, n . w) dw over the sphere.
//!
//! - `exact`: the sum over every level-0 texel of L max(0, n . w) times its
//!   solid angle (the reference).
//! - `sh9`: Ramamoorthi & Hanrahan, "An Efficient Representation for
//!   Irradiance Environment Maps" (SIGGRAPH 2001): L projected on the nine
//!   real spherical harmonics of bands 0-2, E(n) = sum A_l L_lm Y_lm(n) with
//!   A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4. The paper reports about 1%
//!   average and under 5% maximum error on real light probes.
//!
//! Maps made from E store E / pi: the radiance of a white Lambertian
//! surface, so a uniform environment of radiance L gives L.

use std::f32::consts::PI;

use glam::Vec3;
use rayon::prelude::*;

use super::{EnvKind, EnvironmentMap};
use crate::color::Rgba;
use crate::error::Result;
use crate::names::names;

/// How irradiance is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum IrradianceMethod {
    /// Nine spherical-harmonic coefficients.
    #[default]
    Sh9,
    /// The cosine-weighted sum over every texel.
    Exact,
}

names!(IrradianceMethod, "irradiance method", { Sh9 => "sh9", Exact => "exact" });

/// The nine real spherical harmonics of bands 0-2 at unit direction `d`, in
/// the order (0,0), (1,-1), (1,0), (1,1), (2,-2), (2,-1), (2,0), (2,1), (2,2).
#[must_use]
pub fn sh_basis(d: Vec3) -> [f32; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_095,
        0.488_603 * y,
        0.488_603 * z,
        0.488_603 * x,
        1.092_548 * x * y,
        1.092_548 * y * z,
        0.315_392 * (3.0 * z * z - 1.0),
        1.092_548 * x * z,
        0.546_274 * (x * x - y * y),
    ]
}

/// The convolution with the clamped cosine, per band (R&H's A_l).
const BAND: [f32; 9] = [
    PI,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
];

/// An environment's lighting projected on nine spherical harmonics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sh9 {
    /// L_lm per colour channel, in [`sh_basis`] order.
    pub coefficients: [Vec3; 9],
}

impl Sh9 {
    /// The projection of `env` (level 0, every texel by its solid angle).
    #[must_use]
    pub fn of(env: &EnvironmentMap) -> Self {
        let q = env.quadrature();
        let coefficients = q
            .par_chunks(4096)
            .map(|chunk| {
                let mut c = [Vec3::ZERO; 9];
                for &(d, w, l) in chunk {
                    for (c, y) in c.iter_mut().zip(sh_basis(d)) {
                        *c += l * (y * w);
                    }
                }
                c
            })
            .reduce(
                || [Vec3::ZERO; 9],
                |a, b| std::array::from_fn(|k| a[k] + b[k]),
            );
        Sh9 { coefficients }
    }

    /// Irradiance at unit normal `n`.
    #[must_use]
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        sh_basis(n)
            .iter()
            .zip(self.coefficients.iter().zip(BAND))
            .map(|(y, (c, a))| *c * (a * y))
            .sum()
    }
}

/// The exact irradiance at each unit normal of `normals`.
#[must_use]
pub fn exact_irradiance(env: &EnvironmentMap, normals: &[Vec3]) -> Vec<Vec3> {
    // Structure of arrays, radiance pre-multiplied by solid angle.
    let q = env.quadrature();
    let dirs: Vec<Vec3> = q.iter().map(|t| t.0).collect();
    let power: Vec<Vec3> = q.iter().map(|t| t.2 * t.1).collect();
    let work = crate::progress::Work::new("irradiance", normals.len() as u64);
    normals
        .par_iter()
        .map(|n| {
            let mut e = Vec3::ZERO;
            for (d, p) in dirs.iter().zip(&power) {
                e += *p * n.dot(*d).max(0.0);
            }
            work.add(1);
            e
        })
        .collect()
}

/// The diffuse map of `env`: E / pi at every texel's direction, as `kind`
/// at `size`.
pub fn irradiance_map(
    env: &EnvironmentMap,
    method: IrradianceMethod,
    kind: EnvKind,
    size: u32,
) -> Result<EnvironmentMap> {
    let out = match method {
        IrradianceMethod::Sh9 => {
            let sh = Sh9::of(env);
            EnvironmentMap::from_fn(kind, size, |n| radiance(sh.irradiance(n)))?
        }
        IrradianceMethod::Exact => {
            // Every texel's direction, then one batch of the exact sum.
            super::check_size(kind, size)?;
            let dirs = super::texel_directions(kind, size)?;
            let e = exact_irradiance(env, dirs.texels());
            let texels = e.into_iter().map(radiance).collect();
            let img = crate::image::Image::from_vec(dirs.width(), dirs.height(), texels)?;
            EnvironmentMap::from_layout(kind, size, img)?
        }
    };
    out.with_filter(super::carried_filter(kind, env.filter()))
}

fn radiance(e: Vec3) -> Rgba {
    let e = (e / PI).max(Vec3::ZERO);
    Rgba::new(e.x, e.y, e.z, 1.0)
}

/// How far SH9 irradiance is from the exact one over `normals`: the mean
/// and largest |E_sh9 - E_exact| (luminance), each divided by the largest
/// exact irradiance over `normals`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sh9Error {
    /// Mean error relative to the peak irradiance.
    pub mean: f32,
    /// Largest error relative to the peak irradiance.
    pub max: f32,
}

/// SH9 against the exact irradiance of `env` at `normals`.
#[must_use]
pub fn sh9_error(env: &EnvironmentMap, normals: &[Vec3]) -> Sh9Error {
    let luma = |c: Vec3| c.dot(Vec3::new(0.2126, 0.7152, 0.0722));
    let sh = Sh9::of(env);
    let exact = exact_irradiance(env, normals);
    let peak = exact.iter().map(|e| luma(*e)).fold(0.0, f32::max);
    if peak <= 0.0 || normals.is_empty() {
        return Sh9Error {
            mean: 0.0,
            max: 0.0,
        };
    }
    let errs: Vec<f32> = normals
        .iter()
        .zip(&exact)
        .map(|(n, e)| (luma(sh.irradiance(*n)) - luma(*e)).abs() / peak)
        .collect();
    Sh9Error {
        mean: errs.iter().sum::<f32>() / errs.len() as f32,
        max: errs.iter().copied().fold(0.0, f32::max),
    }
}

/// `count` unit directions spread evenly over the sphere (a Fibonacci
/// lattice), for error reports.
#[must_use]
pub fn sphere_directions(count: usize) -> Vec<Vec3> {
    let golden = PI * (3.0 - 5f32.sqrt());
    (0..count)
        .map(|k| {
            let y = 1.0 - 2.0 * (k as f32 + 0.5) / count as f32;
            let r = (1.0 - y * y).sqrt();
            let phi = golden * k as f32;
            Vec3::new(r * phi.cos(), y, r * phi.sin())
        })
        .collect()
}
