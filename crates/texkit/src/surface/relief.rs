//! Relief mapping (Policarpo, Oliveira & Comba 2005, seed section 2.7,
//! Figures 16 and 17): a per-pixel ray march in texture space against the
//! depth map d = k (1 - h) (conventions of [`super::parallax`]).
//!
//! - a linear search of `linear` (16) equal steps from depth 0 to k finds
//!   the first point at or below the height field, then a binary search of
//!   `binary` (6) steps between it and the step before converges on the
//!   intersection (Figure 16);
//! - self-shadowing: from the hit, a second linear search towards the light
//!   (`linear` steps up to the surface); any point of it below the height
//!   field puts the hit in shadow (Figure 17);
//! - silhouettes: a ray that meets the field outside [0, 1]^2 of a texture
//!   that does not repeat has left the surface; the fragment is discarded.

use glam::{Vec2, Vec3};

use super::height::Heights;

/// A ray's hit on the height field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Where it meets the field.
    pub uv: Vec2,
    /// Its depth there (texture-space units below the surface).
    pub depth: f32,
}

/// One probe of the search, for drawing Figure 16.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// Distance along the ray as depth.
    pub depth: f32,
    /// Whether the probe was at or below the height field.
    pub below: bool,
    /// Whether it belongs to the binary search.
    pub binary: bool,
}

/// The intersection of the view ray (texture-space `view` towards the eye)
/// entering at `uv` with the height field, and the probes it took.
#[must_use]
pub fn search(
    h: &Heights,
    uv: Vec2,
    view: Vec3,
    k: f32,
    linear: u32,
    binary: u32,
    trace: Option<&mut Vec<Probe>>,
) -> Hit {
    let mut sink = Vec::new();
    let probes = trace.unwrap_or(&mut sink);
    if view.z <= 0.0 || k <= 0.0 {
        return Hit { uv, depth: 0.0 };
    }
    let slope = view.truncate() / view.z;
    let at = |t: f32| uv - slope * t;
    let below = |t: f32| t >= k * (1.0 - h.at(at(t)));
    let n = linear.max(1);
    let step = k / n as f32;
    // The first step at or below the field (the last one if none).
    let mut hi = k;
    for i in 1..=n {
        let t = step * i as f32;
        let b = below(t);
        probes.push(Probe {
            depth: t,
            below: b,
            binary: false,
        });
        if b {
            hi = t;
            break;
        }
    }
    let mut lo = (hi - step).max(0.0);
    for _ in 0..binary {
        let mid = 0.5 * (lo + hi);
        let b = below(mid);
        probes.push(Probe {
            depth: mid,
            below: b,
            binary: true,
        });
        if b {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    Hit {
        uv: at(t),
        depth: t,
    }
}

/// 1 where the light (texture-space direction `light` towards it) reaches
/// `hit`, 0 where the height field blocks it or it is below the surface.
#[must_use]
pub fn lit(h: &Heights, hit: Hit, light: Vec3, k: f32, steps: u32) -> f32 {
    if light.z <= 0.0 {
        return 0.0;
    }
    if hit.depth <= 0.0 {
        return 1.0;
    }
    let slope = light.truncate() / light.z;
    let n = steps.max(1);
    // A little slack so the hit does not shadow itself.
    let bias = 0.5 * k / n as f32;
    for j in 1..n {
        let t = hit.depth * (1.0 - j as f32 / n as f32);
        let uv = hit.uv + slope * (hit.depth - t);
        if k * (1.0 - h.at(uv)) < t - bias {
            return 0.0;
        }
    }
    1.0
}
