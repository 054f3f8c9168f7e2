//! Parallax mapping (Kaneko et al. 2001, seed section 2.6) and parallax
//! occlusion mapping (steep parallax, Tatarchuk 2006).
//!
//! The polygon is the top of the relief; a texel of height h lies
//! d = k (1 - h) below it (k = `height_scale`, texture-space units). The
//! view vector V = (a, b, c) in texture space points from the surface to
//! the eye; the viewing ray below the surface is uv - (a, b) / c t at depth t.
//!
//! - `parallax`: uv' = uv - (a, b) / c d(uv), one height read;
//! - with offset limiting (Welsh 2004): uv' = uv - (a, b) / |V| d(uv), so the
//!   shift never exceeds the depth at grazing angles;
//! - `pom`: `steps` (16) layers from depth 0 to k; the ray's first layer at or
//!   below the height field, and the linear interpolation of t - d between
//!   it and the layer before.

use glam::{Vec2, Vec3};

use super::height::Heights;

/// Kaneko's parallax offset; `limit` for Welsh's offset limiting.
#[must_use]
pub fn parallax(h: &Heights, uv: Vec2, view: Vec3, k: f32, limit: bool) -> Vec2 {
    if view.z <= 0.0 {
        return uv;
    }
    let d = k * (1.0 - h.at(uv));
    let per_depth = if limit {
        view.truncate() / view.length()
    } else {
        view.truncate() / view.z
    };
    uv - per_depth * d
}

/// Where the view ray meets the height field by the layered search; the
/// ray's depth there.
#[must_use]
pub fn occlusion(h: &Heights, uv: Vec2, view: Vec3, k: f32, steps: u32) -> (Vec2, f32) {
    if view.z <= 0.0 || k <= 0.0 {
        return (uv, 0.0);
    }
    let slope = view.truncate() / view.z;
    let at = |t: f32| uv - slope * t;
    let gap = |t: f32| t - k * (1.0 - h.at(at(t)));
    let n = steps.max(1);
    let (mut t0, mut g0) = (0.0, gap(0.0));
    if g0 >= 0.0 {
        return (uv, 0.0);
    }
    for i in 1..=n {
        let t1 = k * i as f32 / n as f32;
        let g1 = gap(t1);
        if g1 >= 0.0 {
            let t = t0 + (t1 - t0) * (-g0 / (g1 - g0));
            return (at(t), t);
        }
        (t0, g0) = (t1, g1);
    }
    (at(k), k)
}
