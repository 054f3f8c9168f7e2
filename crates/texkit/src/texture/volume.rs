//! 3D raster (volume) textures (seed section 2: textures of one, two or
//! three dimensions).
//!
//! A [`Volume`] is W x H x D linear-light RGBA texels; texel (i, j, k)
//! covers [i, i + 1] / W x [j, j + 1] / H x [k, k + 1] / D of texture space
//! [0, 1]^3, its centre at ((i + 1/2) / W, ...), as in 2D. A
//! [`Texture3D`] is a volume and its mip pyramid (each level the 2 x 2 x 2
//! box mean of the one before, odd sizes rounding down, to 1 x 1 x 1), with
//! a wrap mode per axis:
//! - `nearest`: the texel containing p;
//! - `trilinear`: the eight texels around p W - 1/2, blended (the 3D
//!   bilinear);
//! - `sample_lod(p, lod)`: trilinear on levels floor(lod) and floor(lod) + 1,
//!   blended by its fraction (the 3D mip-mapping); lod <= 0 reads level 0.
//!
//! `Solid::bake_volume` (in `procedural::solid`) samples a solid texture
//! at the texel centres of a box in its space; sampling the baked volume at
//! a point of the box returns the solid's colour there to within the
//! volume's resolution.
//!
//! File format (`.tkv`, [`Volume::write`] / [`Volume::read`]): the 4 bytes
//! `TKV1`, then W, H, D as little-endian u32, then W H D texels of four
//! little-endian f32 (linear R, G, B, A), x fastest, then y, then z.

use glam::{Vec3, Vec4};

use super::wrap::{remap, WrapMode};
use crate::color::Rgba;
use crate::error::{Error, Result};

/// The most texels a volume may hold (2^28, 4 GiB as RGBA f32).
pub const MAX_TEXELS: u64 = 1 << 28;

/// W x H x D linear-light RGBA texels, x fastest, then y, then z.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    size: [u32; 3],
    texels: Vec<Rgba>,
}

impl Volume {
    /// A volume of `size` texels from `f(i, j, k)`.
    pub fn from_fn(size: [u32; 3], mut f: impl FnMut(u32, u32, u32) -> Rgba) -> Result<Self> {
        let n = size
            .iter()
            .fold(1u64, |n, &s| n.saturating_mul(u64::from(s)));
        if size.contains(&0) || n > MAX_TEXELS {
            return Err(Error::invalid(
                "volume size",
                format!(
                    "{} x {} x {}; each side at least 1 and at most {MAX_TEXELS} texels in all",
                    size[0], size[1], size[2]
                ),
            ));
        }
        let mut texels = Vec::with_capacity(n as usize);
        for k in 0..size[2] {
            for j in 0..size[1] {
                for i in 0..size[0] {
                    texels.push(f(i, j, k));
                }
            }
        }
        Ok(Volume { size, texels })
    }

    /// The volume in the `.tkv` format (see the module docs), written to a
    /// temporary file and renamed.
    pub fn write(&self, path: &std::path::Path) -> Result<()> {
        let mut bytes = Vec::with_capacity(16 + self.texels.len() * 16);
        bytes.extend_from_slice(b"TKV1");
        for s in self.size {
            bytes.extend_from_slice(&s.to_le_bytes());
        }
        for t in &self.texels {
            for c in t.to_vec4().to_array() {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        crate::image::write_bytes_atomically(path, &bytes)
    }

    /// Reads a `.tkv` volume; truncated, oversized or non-finite files are
    /// errors that say so.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let bytes = crate::limits::read_input(path)?;
        let bad = |m: String| Error::Decode {
            path: path.to_path_buf(),
            message: m,
        };
        if bytes.len() < 16 || &bytes[..4] != b"TKV1" {
            return Err(bad("not a texkit volume (expected the TKV1 header)".into()));
        }
        let word =
            |i: usize| u32::from_le_bytes(bytes[4 + 4 * i..8 + 4 * i].try_into().expect("4 bytes"));
        let size = [word(0), word(1), word(2)];
        let n = size
            .iter()
            .fold(1u64, |n, &s| n.saturating_mul(u64::from(s)));
        if size.contains(&0) || n > MAX_TEXELS {
            return Err(bad(format!(
                "size {} x {} x {} is out of range",
                size[0], size[1], size[2]
            )));
        }
        if bytes.len() as u64 != 16 + n * 16 {
            return Err(bad(format!(
                "{} bytes; a {} x {} x {} volume has {}",
                bytes.len(),
                size[0],
                size[1],
                size[2],
                16 + n * 16
            )));
        }
        let texels: Vec<Rgba> = bytes[16..]
            .chunks_exact(16)
            .map(|t| {
                let f =
                    |i: usize| f32::from_le_bytes(t[4 * i..4 * i + 4].try_into().expect("4 bytes"));
                Rgba::new(f(0), f(1), f(2), f(3))
            })
            .collect();
        if texels.iter().any(|t| !t.to_vec4().is_finite()) {
            return Err(bad("it holds NaN or infinite texels".into()));
        }
        Ok(Volume { size, texels })
    }

    /// Texels along x, y and z.
    #[must_use]
    pub fn size(&self) -> [u32; 3] {
        self.size
    }

    /// Texel (i, j, k).
    #[must_use]
    pub fn get(&self, i: u32, j: u32, k: u32) -> Rgba {
        let [w, h, _] = self.size;
        self.texels[((k as usize * h as usize) + j as usize) * w as usize + i as usize]
    }

    /// The texels, x fastest.
    #[must_use]
    pub fn texels(&self) -> &[Rgba] {
        &self.texels
    }

    /// The next pyramid level: 2 x 2 x 2 box means (a side of 1 stays 1).
    fn half(&self) -> Volume {
        let [w, h, d] = self.size;
        let next = [(w / 2).max(1), (h / 2).max(1), (d / 2).max(1)];
        let pick = |n: u32, m: u32, i: u32| {
            if n == 1 {
                [0, 0]
            } else if m == n {
                [i, i]
            } else {
                [2 * i, 2 * i + 1]
            }
        };
        Volume::from_fn(next, |i, j, k| {
            let mut sum = Vec4::ZERO;
            for z in pick(d, next[2], k) {
                for y in pick(h, next[1], j) {
                    for x in pick(w, next[0], i) {
                        sum += self.get(x, y, z).to_vec4();
                    }
                }
            }
            (sum / 8.0).into()
        })
        .expect("a smaller volume fits")
    }
}

/// A volume with its mip pyramid and wrap modes.
#[derive(Clone, Debug)]
pub struct Texture3D {
    levels: Vec<Volume>,
    wrap: [WrapMode; 3],
}

impl Texture3D {
    /// The texture of a volume (its pyramid built now), repeat on every axis.
    #[must_use]
    pub fn new(volume: Volume) -> Self {
        let mut levels = vec![volume];
        while levels.last().expect("level 0").size.iter().any(|&s| s > 1) {
            let next = levels.last().expect("level 0").half();
            levels.push(next);
        }
        Texture3D {
            levels,
            wrap: [WrapMode::Repeat; 3],
        }
    }

    /// The same texture with other wrap modes (x, y, z).
    #[must_use]
    pub fn with_wrap(mut self, wrap: [WrapMode; 3]) -> Self {
        self.wrap = wrap;
        self
    }

    /// The pyramid, level 0 first.
    #[must_use]
    pub fn levels(&self) -> &[Volume] {
        &self.levels
    }

    /// The texel containing `p` (border wrap outside: transparent black;
    /// non-finite p: transparent black).
    #[must_use]
    pub fn nearest(&self, p: Vec3) -> Rgba {
        let v = &self.levels[0];
        if !p.is_finite() {
            return Rgba::TRANSPARENT;
        }
        let mut idx = [0u32; 3];
        for a in 0..3 {
            let t = (p[a] * v.size[a] as f32).clamp(-1e9, 1e9).floor() as i32;
            match remap(t, v.size[a], self.wrap[a]) {
                Some(i) => idx[a] = i,
                None => return Rgba::TRANSPARENT,
            }
        }
        v.get(idx[0], idx[1], idx[2])
    }

    /// The eight texels around `p` blended on level 0.
    #[must_use]
    pub fn trilinear(&self, p: Vec3) -> Rgba {
        self.trilinear_on(0, p)
    }

    /// Trilinear on `level`.
    fn trilinear_on(&self, level: usize, p: Vec3) -> Rgba {
        let v = &self.levels[level];
        if !p.is_finite() {
            return Rgba::TRANSPARENT;
        }
        let mut i0 = [None; 3];
        let mut i1 = [None; 3];
        let mut f = [0f32; 3];
        for a in 0..3 {
            let x = (p[a] * v.size[a] as f32).clamp(-1e9, 1e9) - 0.5;
            let fl = x.floor();
            f[a] = x - fl;
            i0[a] = remap(fl as i32, v.size[a], self.wrap[a]);
            i1[a] = remap(fl as i32 + 1, v.size[a], self.wrap[a]);
        }
        let mut sum = Vec4::ZERO;
        for corner in 0..8 {
            let pick = |a: usize| {
                if corner >> a & 1 == 0 {
                    (i0[a], 1.0 - f[a])
                } else {
                    (i1[a], f[a])
                }
            };
            let ((x, wx), (y, wy), (z, wz)) = (pick(0), pick(1), pick(2));
            if let (Some(x), Some(y), Some(z)) = (x, y, z) {
                sum += v.get(x, y, z).to_vec4() * (wx * wy * wz);
            }
        }
        sum.into()
    }

    /// 3D mip-mapping: trilinear on levels floor(lod) and floor(lod) + 1,
    /// blended; lod <= 0 (or NaN) reads level 0, beyond the last level the
    /// last.
    #[must_use]
    pub fn sample_lod(&self, p: Vec3, lod: f32) -> Rgba {
        let last = self.levels.len() - 1;
        if lod.is_nan() || lod <= 0.0 {
            return self.trilinear_on(0, p);
        }
        let d0 = lod.floor();
        let k = d0 as usize;
        if k >= last {
            return self.trilinear_on(last, p);
        }
        let t = lod - d0;
        let a = self.trilinear_on(k, p).to_vec4();
        let b = self.trilinear_on(k + 1, p).to_vec4();
        (a * (1.0 - t) + b * t).into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Volume {
        // red = i + 10 j + 100 k on 2 x 2 x 2.
        Volume::from_fn([2, 2, 2], |i, j, k| {
            Rgba::new((i + 10 * j + 100 * k) as f32, 0.0, 0.0, 1.0)
        })
        .unwrap()
    }

    #[test]
    fn trilinear_hand_computed() {
        let t = Texture3D::new(ramp()).with_wrap([WrapMode::Clamp; 3]);
        // Texel centres return the texels.
        assert_eq!(t.trilinear(Vec3::new(0.25, 0.75, 0.25)).r, 10.0);
        assert_eq!(t.trilinear(Vec3::new(0.75, 0.75, 0.75)).r, 111.0);
        // The middle: the mean of all eight, 55.5.
        assert_eq!(t.trilinear(Vec3::splat(0.5)).r, 55.5);
        // p = (0.5, 0.25, 0.375): x halfway (0.5), y on row 0, z a quarter of
        // the way from layer 0 to layer 1: 0.5 + 0 + 25.
        assert!((t.trilinear(Vec3::new(0.5, 0.25, 0.375)).r - 25.5).abs() < 1e-5);
        assert_eq!(t.nearest(Vec3::new(0.9, 0.1, 0.6)).r, 101.0);
        // Repeat: 1.25 is texel 0 again.
        let r = Texture3D::new(ramp());
        assert_eq!(r.nearest(Vec3::new(1.25, 0.0, 0.0)).r, 0.0);
        assert_eq!(r.trilinear(Vec3::NAN), Rgba::TRANSPARENT);
    }

    #[test]
    fn pyramid_levels_are_box_means() {
        let t = Texture3D::new(ramp());
        assert_eq!(t.levels().len(), 2);
        assert_eq!(t.levels()[1].size(), [1, 1, 1]);
        assert_eq!(t.levels()[1].get(0, 0, 0).r, 55.5);
        // lod 0.5 halfway between a texel centre of level 0 and the mean.
        let c = Vec3::splat(0.25);
        assert!((t.sample_lod(c, 0.5).r - 27.75).abs() < 1e-5);
        assert_eq!(t.sample_lod(c, 9.0).r, 55.5);
        // Odd sizes round down; flat volumes keep their thin side.
        let v = Volume::from_fn([5, 1, 3], |i, _, k| {
            Rgba::new((i + k) as f32, 0.0, 0.0, 1.0)
        })
        .unwrap();
        let t = Texture3D::new(v);
        let sizes: Vec<[u32; 3]> = t.levels().iter().map(Volume::size).collect();
        assert_eq!(sizes, [[5, 1, 3], [2, 1, 1], [1, 1, 1]]);
    }

    #[test]
    fn volumes_round_trip_and_bad_files_are_refused() {
        let dir = std::env::temp_dir().join(format!("texkit-volume-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("v.tkv");
        let v = ramp();
        v.write(&path).unwrap();
        assert_eq!(Volume::read(&path).unwrap(), v);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(Volume::read(&path)
            .unwrap_err()
            .to_string()
            .contains("bytes"));
        std::fs::write(&path, b"PNG!").unwrap();
        assert!(Volume::read(&path)
            .unwrap_err()
            .to_string()
            .contains("TKV1"));
        let mut huge = b"TKV1".to_vec();
        for _ in 0..3 {
            huge.extend_from_slice(&u32::MAX.to_le_bytes());
        }
        std::fs::write(&path, &huge).unwrap();
        assert!(Volume::read(&path)
            .unwrap_err()
            .to_string()
            .contains("out of range"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn volumes_past_the_texel_limit_are_refused() {
        assert!(Volume::from_fn([1 << 10, 1 << 10, 1 << 10], |_, _, _| Rgba::TRANSPARENT).is_err());
    }
}
