//! Environment mapping (seed section 2.3): the surroundings of an object
//! stored as a texture over directions, read by direction.
//!
//! An [`EnvironmentMap`] is one of four parametrizations ([`EnvKind`]):
//! the sphere map (`sphere.rs`), the cube map ([`cube`]), the seed's
//! cylinder and the latitude-longitude panorama (`cylinder.rs`). Each is a
//! direction <-> texture-coordinate mapping written once over forward-mode
//! derivatives, so a lookup [`EnvCoord`] (a direction and its screen
//! derivatives) becomes a [`TexCoord`] with exact uv derivatives and is
//! filtered like any 2D lookup: mirror reflections on curved surfaces pick
//! their mip level from how fast the reflected direction turns.
//!
//! - sphere, cylinder and latlong maps are a [`Texture2D`] (every filter;
//!   clamp on v, repeat on u for the two cylindrical ones); a latlong
//!   lookup's u derivatives are scaled by sin(theta) before filtering, the
//!   footprint in texels of the ring's true width, so the poles are not
//!   blurred by rows that are W texels around a tiny ring;
//! - cube maps filter seamlessly across faces (nearest, bilinear, trilinear,
//!   aniso).
//!
//! A zero, NaN or infinite direction reads [`FALLBACK`] (transparent
//! black); NaN derivatives count as zero.
//!
//! Conversions ([`EnvironmentMap::convert`]) resample with the map's filter
//! and each target texel's footprint. Diffuse lighting ([`irradiance`]) is
//! the cosine-weighted convolution of the map, exact or by nine spherical
//! harmonics; `render::environments` makes maps from a scene.
//!
//! ```
//! use texkit::envmap::{EnvCoord, EnvKind, EnvironmentMap};
//! use texkit::glam::Vec3;
//! use texkit::Rgba;
//!
//! // A sky that brightens upwards, as a 256 x 128 panorama, then a cube.
//! let sky = EnvironmentMap::from_fn(EnvKind::LatLong, 128, |d| {
//!     Rgba::new(0.5 + 0.5 * d.y, 0.5 + 0.5 * d.y, 1.0, 1.0)
//! })?;
//! let cube = sky.convert(EnvKind::Cube, 64)?;
//! let up = cube.sample(EnvCoord::point(Vec3::Y));
//! assert!(up.r > 0.99, "{up:?}");
//! // Diffuse light: irradiance at a normal from nine SH coefficients.
//! let e = cube.sh9().irradiance(Vec3::Y);
//! assert!(e.x > 2.0 && e.x < std::f32::consts::PI);
//! # Ok::<(), texkit::Error>(())
//! ```

pub mod cube;
#[cfg(test)]
mod cube_grad_tests;
pub(crate) mod cylinder;
pub(crate) mod dual;
pub mod irradiance;
pub(crate) mod sphere;

use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::{Vec2, Vec3};
use rayon::prelude::*;

pub use cube::CubeMap;
pub use irradiance::{IrradianceMethod, Sh9};

use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::{ColorSpace, Image, Limits};
use crate::names::names;
use crate::texture::{FilterOptions, TexCoord, Texture2D, Wrap2, WrapMode};
use dual::normalized;

/// What a lookup of an invalid (zero, NaN, infinite) direction returns.
pub const FALLBACK: Rgba = Rgba::TRANSPARENT;

/// An environment map's parametrization.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum EnvKind {
    /// Sphere map (a mirror ball seen from +z), square.
    Sphere,
    /// Cube map, six square faces (a 4N x 3N horizontal cross in files).
    Cube,
    /// The seed's cylinder (elevations to +-45 degrees), any aspect.
    Cylinder,
    /// Latitude-longitude panorama, 2 : 1.
    #[default]
    LatLong,
}

names!(EnvKind, "environment map kind", {
    Sphere => "sphere", Cube => "cube", Cylinder => "cylinder", LatLong => "latlong"
}, aliases { "equirect" => LatLong, "equirectangular" => LatLong, "lat-long" => LatLong });

impl EnvKind {
    /// Image size for a map of `size` (a cube's face side; a panorama's
    /// height; the sphere's side; the cylinder's height, its width
    /// round(pi size) for square texels).
    #[must_use]
    pub fn image_size(self, size: u32) -> (u32, u32) {
        match self {
            EnvKind::Sphere => (size, size),
            EnvKind::Cube => (4 * size, 3 * size),
            EnvKind::Cylinder => (
                ((std::f64::consts::PI * f64::from(size)).round() as u32).max(1),
                size,
            ),
            EnvKind::LatLong => (2 * size, size),
        }
    }
}

/// One environment lookup: a direction (any length) and its derivatives
/// along the screen's x and y.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvCoord {
    /// The direction looked along.
    pub dir: Vec3,
    /// d(dir)/dx.
    pub dx: Vec3,
    /// d(dir)/dy.
    pub dy: Vec3,
}

impl EnvCoord {
    /// A lookup without a footprint (level 0).
    #[must_use]
    pub const fn point(dir: Vec3) -> Self {
        EnvCoord {
            dir,
            dx: Vec3::ZERO,
            dy: Vec3::ZERO,
        }
    }
}

#[derive(Clone, Debug)]
enum Data {
    Flat(Texture2D),
    Cube(Arc<CubeMap>),
}

/// An environment map: texels over directions, a parametrization and a
/// filter. Cloning is cheap.
#[derive(Clone, Debug)]
pub struct EnvironmentMap {
    kind: EnvKind,
    data: Data,
    /// Its nine SH coefficients, projected on first use (diffuse lighting).
    sh9: Arc<OnceLock<Sh9>>,
}

/// An environment map to make from a scene
/// (`render::bake_environments`): seen from `center`, without the objects
/// that read it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Generate {
    /// The parametrization.
    pub kind: EnvKind,
    /// The point the map is seen from (the mapped object's centre).
    pub center: Vec3,
    /// The map's size ([`EnvKind::image_size`]).
    pub size: u32,
}

/// Largest map `size` ([`EnvKind::image_size`]) texkit makes.
pub const MAX_SIZE: u32 = 8192;

impl EnvironmentMap {
    /// A map from an image laid out as `kind` says: a square sphere map, a
    /// 2 : 1 panorama, a cylinder of any aspect, a 4N x 3N cube cross.
    pub fn from_image(img: Image<Rgba>, kind: EnvKind) -> Result<Self> {
        let (w, h) = (img.width(), img.height());
        let shape = |expected: &str| {
            Error::invalid_environment(
                "environment map",
                format!("a {kind} map must be {expected}; got {w} x {h}"),
            )
        };
        let data = match kind {
            EnvKind::Cube => Data::Cube(Arc::new(CubeMap::from_cross(&img)?)),
            EnvKind::Sphere if w != h => return Err(shape("square")),
            EnvKind::LatLong if w != 2 * h => return Err(shape("twice as wide as high (2 : 1)")),
            EnvKind::Sphere => {
                Data::Flat(Texture2D::from_image(img)?.with_wrap(Wrap2::both(WrapMode::Clamp)))
            }
            EnvKind::Cylinder | EnvKind::LatLong => {
                Data::Flat(Texture2D::from_image(img)?.with_wrap(Wrap2 {
                    u: WrapMode::Repeat,
                    v: WrapMode::Clamp,
                }))
            }
        };
        Ok(EnvironmentMap::new(kind, data))
    }

    fn new(kind: EnvKind, data: Data) -> Self {
        EnvironmentMap {
            kind,
            data,
            sh9: Arc::default(),
        }
    }

    /// The map's lighting on nine spherical harmonics ([`Sh9::of`]),
    /// computed once.
    #[must_use]
    pub fn sh9(&self) -> &Sh9 {
        self.sh9.get_or_init(|| Sh9::of(self))
    }

    /// A cube map.
    #[must_use]
    pub fn from_cube(cube: CubeMap) -> Self {
        EnvironmentMap::new(EnvKind::Cube, Data::Cube(Arc::new(cube)))
    }

    /// Reads an image file (HDR and EXR linear, 8-bit files sRGB-decoded).
    pub fn load(path: impl AsRef<Path>, kind: EnvKind) -> Result<Self> {
        let path = path.as_ref();
        let img = Image::load(path, ColorSpace::Srgb)?;
        EnvironmentMap::from_image(img, kind).map_err(|e| match e {
            Error::InvalidArgument { message, .. } => Error::Decode {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })
    }

    /// A map of `kind` and `size` whose texels are `f` of their centre's
    /// unit direction (sphere-map texels outside the disc take -z's).
    pub fn from_fn(kind: EnvKind, size: u32, f: impl Fn(Vec3) -> Rgba + Sync) -> Result<Self> {
        check_size(kind, size)?;
        let img = texel_directions(kind, size)?;
        let texels: Vec<Rgba> = img.texels().par_iter().map(|&d| f(d)).collect();
        EnvironmentMap::from_layout(
            kind,
            size,
            Image::from_vec(img.width(), img.height(), texels)?,
        )
    }

    /// A map from texels in the layout of [`texel_directions`].
    pub(crate) fn from_layout(kind: EnvKind, size: u32, img: Image<Rgba>) -> Result<Self> {
        if kind == EnvKind::Cube {
            return Ok(EnvironmentMap::from_cube(CubeMap::from_faces(
                split_faces(&img, size),
            )?));
        }
        EnvironmentMap::from_image(img, kind)
    }

    /// Writes the map (a cube as its cross): `.exr` linear, `.png` sRGB.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.to_image().save(path, ColorSpace::Srgb)
    }

    /// Level 0 as an image in the file layout of [`EnvironmentMap::from_image`].
    #[must_use]
    pub fn to_image(&self) -> Image<Rgba> {
        match &self.data {
            Data::Flat(t) => t.mipmap().level(0),
            Data::Cube(c) => c.to_cross(),
        }
    }

    /// The parametrization.
    #[must_use]
    pub fn kind(&self) -> EnvKind {
        self.kind
    }

    /// Level-0 size: (width, height) of the image, or of one cube face.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        match &self.data {
            Data::Flat(t) => (t.width(), t.height()),
            Data::Cube(c) => (c.size(), c.size()),
        }
    }

    /// The cube map, for a cube.
    #[must_use]
    pub fn as_cube(&self) -> Option<&CubeMap> {
        match &self.data {
            Data::Cube(c) => Some(c),
            Data::Flat(_) => None,
        }
    }

    /// The filter lookups use.
    #[must_use]
    pub fn filter(&self) -> FilterOptions {
        match &self.data {
            Data::Flat(t) => t.filter(),
            Data::Cube(c) => c.filter(),
        }
    }

    /// The same map with another filter (cube maps: nearest, bilinear,
    /// trilinear or aniso).
    pub fn with_filter(self, options: impl Into<FilterOptions>) -> Result<Self> {
        let options = options.into();
        let data = match self.data {
            Data::Flat(t) => Data::Flat(t.with_filter(options)),
            Data::Cube(c) => Data::Cube(Arc::new((*c).clone().with_filter(options)?)),
        };
        Ok(EnvironmentMap { data, ..self })
    }

    /// Face (0 except for cubes) and uv of a direction; `None` for a zero
    /// or non-finite one.
    #[must_use]
    pub fn coord(&self, dir: Vec3) -> Option<(usize, Vec2)> {
        let (face, t) = self.tex_coord(&EnvCoord::point(dir))?;
        Some((face, t.uv))
    }

    /// The unit direction of uv on `face` (0 except for cubes); `None`
    /// outside the sphere map's disc or for uv outside [0, 1].
    #[must_use]
    pub fn direction(&self, face: usize, uv: Vec2) -> Option<Vec3> {
        if !(uv.cmpge(Vec2::ZERO).all() && uv.cmple(Vec2::ONE).all()) {
            return None;
        }
        match self.kind {
            EnvKind::Sphere => sphere::direction(uv),
            EnvKind::Cube => (face < 6).then(|| cube::direction(face, uv).normalize()),
            EnvKind::Cylinder => Some(cylinder::cylinder_direction(uv)),
            EnvKind::LatLong => Some(cylinder::latlong_direction(uv)),
        }
    }

    /// The face (0 except for cubes) and texture coordinate, with its exact
    /// uv derivatives, that a lookup reads; `None` for an invalid direction.
    #[must_use]
    pub fn tex_coord(&self, c: &EnvCoord) -> Option<(usize, TexCoord)> {
        let len = c.dir.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let clean = |v: Vec3| Vec3::select(v.is_finite_mask(), v, Vec3::ZERO);
        let d = normalized(c.dir, clean(c.dx), clean(c.dy));
        let (face, u, v) = match self.kind {
            EnvKind::Sphere => {
                let (u, v) = sphere::coord(d);
                (0, u, v)
            }
            EnvKind::Cube => cube::coord(d),
            EnvKind::Cylinder => {
                let (u, v) = cylinder::cylinder_coord(d);
                (0, u, v)
            }
            EnvKind::LatLong => {
                let (u, v) = cylinder::latlong_coord(d);
                (0, u, v)
            }
        };
        let (uv, dx, dy) = dual::split(u, v);
        Some((face, TexCoord::new(uv, dx, dy)))
    }

    /// One filtered lookup.
    #[must_use]
    pub fn sample(&self, c: EnvCoord) -> Rgba {
        let mut out = [FALLBACK];
        self.sample_many(&[c], &mut out)
            .expect("one lookup, one result");
        out[0]
    }

    /// Filtered lookups of `coords` into `out` (the same length), in parallel.
    pub fn sample_many(&self, coords: &[EnvCoord], out: &mut [Rgba]) -> Result<()> {
        if coords.len() != out.len() {
            return Err(Error::invalid_filter(
                "lookup",
                format!("{} coordinates for {} results", coords.len(), out.len()),
            ));
        }
        match &self.data {
            Data::Flat(t) => {
                let mut valid = vec![true; coords.len()];
                let tcs: Vec<TexCoord> = coords
                    .par_iter()
                    .zip(valid.par_iter_mut())
                    .map(|(c, ok)| match self.tex_coord(c) {
                        Some((_, t)) if self.kind == EnvKind::LatLong => pole_footprint(t),
                        Some((_, t)) => t,
                        None => {
                            *ok = false;
                            TexCoord::point(0.5, 0.5)
                        }
                    })
                    .collect();
                t.sample_many(&tcs, out)?;
                for (o, ok) in out.iter_mut().zip(valid) {
                    if !ok {
                        *o = FALLBACK;
                    }
                }
            }
            Data::Cube(cube) => {
                const CHUNK: usize = 4096;
                let work = crate::progress::Work::new("lookups", out.len() as u64);
                out.par_chunks_mut(CHUNK)
                    .zip(coords.par_chunks(CHUNK))
                    .for_each(|(o, c)| {
                        for (o, c) in o.iter_mut().zip(c) {
                            *o = match self.tex_coord(c) {
                                Some((face, t)) => cube.lookup(face, t.uv, t.dx, t.dy).into(),
                                None => FALLBACK,
                            };
                        }
                        work.add(o.len() as u64);
                    });
            }
        }
        Ok(())
    }

    /// This map resampled as `kind` at `size`, each target texel filtered
    /// over its own footprint with this map's filter.
    pub fn convert(&self, kind: EnvKind, size: u32) -> Result<EnvironmentMap> {
        check_size(kind, size)?;
        let (w, h) = kind.image_size(size);
        let dirs = texel_directions(kind, size)?;
        // A texel's footprint: half the difference of its neighbours'
        // directions along each axis (on the same face for cubes).
        let cell = |x: u32, y: u32| -> (u32, u32, u32, u32) {
            match kind {
                EnvKind::Cube => {
                    let (fx, fy) = (x / size * size, y / size * size);
                    (fx, fy, size, size)
                }
                _ => (0, 0, w, h),
            }
        };
        let coords: Vec<EnvCoord> = (0..h)
            .into_par_iter()
            .flat_map_iter(|y| {
                let dirs = &dirs;
                (0..w).map(move |x| {
                    let d = dirs.get(x, y);
                    let (x0, y0, cw, ch) = cell(x, y);
                    let at = |a: u32, b: u32| {
                        dirs.get(a.clamp(x0, x0 + cw - 1), b.clamp(y0, y0 + ch - 1))
                    };
                    let step =
                        |a: Vec3, b: Vec3, n: u32| if n > 1 { (a - b) * 0.5 } else { Vec3::ZERO };
                    EnvCoord {
                        dir: d,
                        dx: step(at(x + 1, y), at(x.saturating_sub(1), y), cw),
                        dy: step(at(x, y + 1), at(x, y.saturating_sub(1)), ch),
                    }
                })
            })
            .collect();
        let mut texels = vec![FALLBACK; coords.len()];
        self.sample_many(&coords, &mut texels)?;
        let out = EnvironmentMap::from_layout(kind, size, Image::from_vec(w, h, texels)?)?;
        out.with_filter(carried_filter(kind, self.filter()))
    }

    /// Level-0 texels as (unit direction, solid angle, linear RGB): a
    /// quadrature of the whole sphere, for the irradiance integrals. The
    /// cylinder's caps (which read its edge rows) are added as rings.
    pub(crate) fn quadrature(&self) -> Vec<(Vec3, f32, Vec3)> {
        match &self.data {
            Data::Cube(c) => {
                let n = c.size();
                (0..6)
                    .flat_map(|f| {
                        let face = c.face(f, 0);
                        (0..n * n).map(move |k| {
                            let (i, j) = (k % n, k / n);
                            let uv = crate::texture::texel_centre(i, j, n, n);
                            (
                                cube::direction(f, uv).normalize(),
                                cube::texel_solid_angle(i, j, n),
                                face.get(i, j).to_vec4().truncate(),
                            )
                        })
                    })
                    .collect()
            }
            Data::Flat(t) => flat_quadrature(self.kind, &t.mipmap().level(0)),
        }
    }
}

/// A panorama lookup's footprint in texels of the row's true width: the u
/// derivatives times sin(theta). A row near a pole holds the same W texels
/// over a ring sin(theta) as long as the equator's, so the exact footprint
/// spans many near-identical texels in u; filters reading it as it is would
/// take a level (or, for aniso, a minor axis) as wide as the whole ring and
/// blur the pole across tens of degrees.
fn pole_footprint(mut t: TexCoord) -> TexCoord {
    let s = (t.uv.y.clamp(0.0, 1.0) * std::f32::consts::PI).sin();
    t.dx.x *= s;
    t.dy.x *= s;
    t
}

/// The filter a map made from another keeps: the same, or trilinear for
/// a cube made from a map with a filter cubes lack.
pub(crate) fn carried_filter(kind: EnvKind, options: FilterOptions) -> FilterOptions {
    if kind == EnvKind::Cube && !cube::CUBE_FILTERS.contains(&options.filter) {
        FilterOptions::default()
    } else {
        options
    }
}

/// Sub-texels a side of the sphere map's rim texels in [`flat_quadrature`].
const RIM_SUBSAMPLES: u32 = 8;

/// Sub-rings the cylinder's caps are integrated with.
const CAP_RINGS: u32 = 64;

fn flat_quadrature(kind: EnvKind, img: &Image<Rgba>) -> Vec<(Vec3, f32, Vec3)> {
    use std::f32::consts::PI;
    let (w, h) = (img.width(), img.height());
    let mut q = Vec::with_capacity((w * h) as usize);
    let colour = |i: u32, j: u32| img.get(i, j).to_vec4().truncate();
    let dphi = 2.0 * PI / w as f32;
    for j in 0..h {
        for i in 0..w {
            let uv = crate::texture::texel_centre(i, j, w, h);
            match kind {
                EnvKind::Sphere => {
                    // Near the rim a texel spans a wide range of directions
                    // (and across it only part is inside): sub-texels there.
                    let far = Vec2::new(
                        (2.0 * uv.x - 1.0).abs() + 1.0 / w as f32,
                        (2.0 * uv.y - 1.0).abs() + 1.0 / h as f32,
                    );
                    let k = if far.length_squared() > 0.5 {
                        RIM_SUBSAMPLES
                    } else {
                        1
                    };
                    let area = 1.0 / (w * h * k * k) as f32;
                    for b in 0..k {
                        for a in 0..k {
                            let p = Vec2::new(
                                (i as f32 + (a as f32 + 0.5) / k as f32) / w as f32,
                                (j as f32 + (b as f32 + 0.5) / k as f32) / h as f32,
                            );
                            let p = if k == 1 { uv } else { p };
                            if let Some(d) = sphere::direction(p) {
                                q.push((d, sphere::SOLID_ANGLE_PER_AREA * area, colour(i, j)));
                            }
                        }
                    }
                }
                EnvKind::LatLong => {
                    let (t0, t1) = (j as f32 / h as f32 * PI, (j + 1) as f32 / h as f32 * PI);
                    let omega = (t0.cos() - t1.cos()) * dphi;
                    q.push((cylinder::latlong_direction(uv), omega, colour(i, j)));
                }
                EnvKind::Cylinder => {
                    // Rows are uniform in tan(elevation); the solid angle
                    // between elevations is dphi (sin e1 - sin e0).
                    let e =
                        |r: u32| ((1.0 - 2.0 * r as f32 / h as f32) * cylinder::HALF_HEIGHT).atan();
                    let omega = (e(j).sin() - e(j + 1).sin()) * dphi;
                    q.push((cylinder::cylinder_direction(uv), omega, colour(i, j)));
                }
                EnvKind::Cube => unreachable!("cube maps are not flat"),
            }
        }
    }
    if kind == EnvKind::Cylinder {
        let top = cylinder::HALF_HEIGHT.atan();
        for i in 0..w {
            let phi = ((i as f32 + 0.5) / w as f32 - 0.5) * 2.0 * PI;
            for r in 0..CAP_RINGS {
                let (e0, e1) = (
                    top + (PI / 2.0 - top) * r as f32 / CAP_RINGS as f32,
                    top + (PI / 2.0 - top) * (r + 1) as f32 / CAP_RINGS as f32,
                );
                let e = 0.5 * (e0 + e1);
                let omega = (e1.sin() - e0.sin()) * dphi;
                for (sign, row) in [(1.0, 0), (-1.0, h - 1)] {
                    let d = Vec3::new(e.cos() * phi.sin(), sign * e.sin(), -e.cos() * phi.cos());
                    q.push((d, omega, colour(i, row)));
                }
            }
        }
    }
    q
}

pub(crate) fn check_size(kind: EnvKind, size: u32) -> Result<()> {
    if !(1..=MAX_SIZE).contains(&size) {
        return Err(Error::invalid_environment(
            "environment map size",
            format!("{size}; expected 1 to {MAX_SIZE}"),
        ));
    }
    let (w, h) = kind.image_size(size);
    Limits::DEFAULT.check("environment map", w.into(), h.into())
}

/// The unit direction of every texel centre of a `kind` map of `size`, in
/// its image layout; a cube's faces (storage order) at cells (f % 4, f / 4)
/// of its 4 x 3 image; sphere-map texels outside the disc hold -z.
pub(crate) fn texel_directions(kind: EnvKind, size: u32) -> Result<Image<Vec3>> {
    let (w, h) = kind.image_size(size);
    Image::from_fn(w, h, |x, y| {
        let uv = crate::texture::texel_centre(x, y, w, h);
        match kind {
            EnvKind::Sphere => sphere::direction(uv).unwrap_or(Vec3::NEG_Z),
            EnvKind::Cylinder => cylinder::cylinder_direction(uv),
            EnvKind::LatLong => cylinder::latlong_direction(uv),
            EnvKind::Cube => {
                let f = (y / size * 4 + x / size) as usize;
                let uv = crate::texture::texel_centre(x % size, y % size, size, size);
                if f < 6 {
                    cube::direction(f, uv).normalize()
                } else {
                    Vec3::Z
                }
            }
        }
    })
}

/// The six faces of a `texel_directions` cube layout.
fn split_faces(img: &Image<Rgba>, size: u32) -> [Image<Rgba>; 6] {
    std::array::from_fn(|f| {
        let (x0, y0) = ((f as u32 % 4) * size, (f as u32 / 4) * size);
        Image::from_fn(size, size, |i, j| img.get(x0 + i, y0 + j))
            .expect("a face is smaller than its layout")
    })
}
