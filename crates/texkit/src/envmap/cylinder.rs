//! Cylinder maps: the environment in polar coordinates about the y axis
//! (seed section 2.3). The azimuth phi = atan2(x, -z) gives
//! u = 1/2 + phi / (2 pi), so -z is the middle column and the seam is at +z.
//!
//! - `cylinder`: the seed's cylinder of radius 1 and height 2 around the
//!   centre; v = 1/2 - (y / sqrt(x^2 + z^2)) / 2 covers elevations of
//!   +-45 degrees; steeper directions read the top or bottom row (clamp),
//!   which is how the cylinder's caps are defined. Square texels at an
//!   aspect of pi : 1.
//! - `latlong`: the latitude-longitude panorama of HDR environment files,
//!   v = acos(y) / pi, 2 : 1, the whole sphere.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::dual::{Dir, Dual};

/// Elevation of the cylinder's top row, as y / sqrt(x^2 + z^2).
pub(crate) const HALF_HEIGHT: f32 = 1.0;

/// u of a unit direction (both projections).
fn azimuth(x: Dual, z: Dual) -> Dual {
    x.atan2(-z).scale(0.5 / PI).offset(0.5)
}

/// uv of a unit direction on the cylinder.
pub(crate) fn cylinder_coord([x, y, z]: Dir) -> (Dual, Dual) {
    let rho = (x * x + z * z).sqrt();
    let rho = if rho.v < 1e-6 {
        Dual::constant(1e-6)
    } else {
        rho
    };
    let v = (y / rho).scale(-0.5 / HALF_HEIGHT).offset(0.5);
    (azimuth(x, z), v)
}

/// uv of a unit direction on the latitude-longitude panorama.
pub(crate) fn latlong_coord([x, y, z]: Dir) -> (Dual, Dual) {
    (azimuth(x, z), y.acos().scale(1.0 / PI))
}

/// The unit direction of column position u at elevation tangent `t`.
fn around(u: f32, t: f32) -> Vec3 {
    let phi = (u - 0.5) * 2.0 * PI;
    Vec3::new(phi.sin(), t, -phi.cos()).normalize()
}

/// The unit direction of a uv on the cylinder (v in [0, 1]).
pub(crate) fn cylinder_direction(uv: Vec2) -> Vec3 {
    around(uv.x, (1.0 - 2.0 * uv.y) * HALF_HEIGHT)
}

/// The unit direction of a uv on the panorama.
pub(crate) fn latlong_direction(uv: Vec2) -> Vec3 {
    let phi = (uv.x - 0.5) * 2.0 * PI;
    let theta = uv.y * PI;
    Vec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}
