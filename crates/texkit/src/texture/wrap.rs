//! Wrap modes: what a texel index outside `0..n` refers to. Every texel
//! fetch in texkit goes through [`remap`].

use crate::names::names;

/// What happens at the edge of a texture, chosen per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum WrapMode {
    /// The texture tiles the plane (OpenGL `REPEAT`, OpenImageIO `periodic`).
    #[default]
    Repeat,
    /// Indices outside are clamped to the edge texel (`CLAMP_TO_EDGE`).
    Clamp,
    /// The texture tiles with every other copy flipped (`MIRRORED_REPEAT`).
    Mirror,
    /// Outside is the texture's border colour (`CLAMP_TO_BORDER`, OpenImageIO `black`).
    Border,
}

names!(WrapMode, "wrap mode", { Repeat => "repeat", Clamp => "clamp", Mirror => "mirror", Border => "border" }, aliases { "wrap" => Repeat, "periodic" => Repeat, "clamp_to_edge" => Clamp, "black" => Border, "zero" => Border });

/// The texel index that index `i` refers to in an axis of `n` texels, or
/// `None` when it refers to the border colour.
///
/// `n` must be at least 1. Indices far outside (up to the `i32` range) are
/// handled exactly.
#[inline(always)]
#[must_use]
pub fn remap(i: i32, n: u32, mode: WrapMode) -> Option<u32> {
    let n = n as i32;
    if (0..n).contains(&i) {
        return Some(i as u32);
    }
    match mode {
        WrapMode::Repeat => Some(i.rem_euclid(n) as u32),
        WrapMode::Clamp => Some(i.clamp(0, n - 1) as u32),
        WrapMode::Mirror => {
            // Period 2n: 0..n forwards, then n..2n backwards.
            let period = 2 * i64::from(n);
            let m = i64::from(i).rem_euclid(period);
            Some(if m < i64::from(n) { m } else { period - 1 - m } as u32)
        }
        WrapMode::Border => None,
    }
}

/// `t` (a uv coordinate) moved by whole periods of `mode` into [0, 1)
/// (repeat) or [0, 2) (mirror); unchanged for clamp and border. The texels
/// it refers to are the same, and a footprint around it mostly indexes
/// inside the texture, where [`remap`] is cheapest.
#[inline(always)]
#[must_use]
pub(crate) fn reduce(t: f32, mode: WrapMode) -> f32 {
    match mode {
        WrapMode::Repeat => t - t.floor(),
        WrapMode::Mirror => t - 2.0 * (0.5 * t).floor(),
        WrapMode::Clamp | WrapMode::Border => t,
    }
}

/// Wrap modes for the two axes of a 2D texture.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Wrap2 {
    /// Mode along u (columns).
    pub u: WrapMode,
    /// Mode along v (rows).
    pub v: WrapMode,
}

impl Wrap2 {
    /// `uv` reduced by [`reduce`] on each axis.
    #[inline(always)]
    #[must_use]
    pub(crate) fn reduce(self, uv: glam::Vec2) -> glam::Vec2 {
        glam::Vec2::new(reduce(uv.x, self.u), reduce(uv.y, self.v))
    }

    /// The same mode on both axes.
    #[must_use]
    pub const fn both(mode: WrapMode) -> Self {
        Wrap2 { u: mode, v: mode }
    }
}

impl From<WrapMode> for Wrap2 {
    fn from(m: WrapMode) -> Self {
        Wrap2::both(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mode_on_a_four_texel_axis() {
        let idx = [-5, -4, -1, 0, 3, 4, 5, 7, 8, 9];
        let got = |m| idx.map(|i| remap(i, 4, m));
        let s = |v: [i64; 10]| v.map(|x| if x < 0 { None } else { Some(x as u32) });
        assert_eq!(got(WrapMode::Repeat), s([3, 0, 3, 0, 3, 0, 1, 3, 0, 1]));
        assert_eq!(got(WrapMode::Clamp), s([0, 0, 0, 0, 3, 3, 3, 3, 3, 3]));
        // ... 3 2 1 0 | 0 1 2 3 | 3 2 1 0 | 0 1 ...
        assert_eq!(got(WrapMode::Mirror), s([3, 3, 0, 0, 3, 3, 2, 0, 0, 1]));
        assert_eq!(
            got(WrapMode::Border),
            s([-1, -1, -1, 0, 3, -1, -1, -1, -1, -1])
        );
    }

    #[test]
    fn extreme_indices_and_single_texel_axes() {
        for m in WrapMode::ALL {
            for i in [i32::MIN, i32::MIN + 1, -1, 0, 1, i32::MAX] {
                if let Some(t) = remap(i, 1, m) {
                    assert_eq!(t, 0);
                }
                if let Some(t) = remap(i, 7, m) {
                    assert!(t < 7);
                }
            }
        }
        assert_eq!(remap(i32::MAX, 7, WrapMode::Mirror), Some(1));
    }

    #[test]
    fn names_parse_and_errors_list_the_choices() {
        for m in WrapMode::ALL {
            assert_eq!(m.to_string().parse::<WrapMode>().unwrap(), m);
        }
        assert_eq!("Periodic".parse::<WrapMode>().unwrap(), WrapMode::Repeat);
        let e = "repaet".parse::<WrapMode>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown wrap mode 'repaet'; expected one of: repeat, clamp, mirror, border"
        );
    }
}
