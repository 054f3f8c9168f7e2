//! Figures of the seed's sections 1, 2.1 and 3 (parametrization, texture
//! mapping, perspective correctness), rendered from the scene files in
//! `scenes/` (compiled into the binary; they use built-in textures only).

use texkit::glam::Vec2;
use texkit::procedural::pattern::{checker_image, test_card};
use texkit::{render, Aov, Filter, Image, Interp, Rgba, Scene};

use super::{draw_line, row, Figure};

const FIG01: &str = include_str!("../../../../scenes/fig01_texture_gradient.toml");
const FIG02: &str = include_str!("../../../../scenes/fig02_mapping.toml");
const FIG05: &str = include_str!("../../../../scenes/fig05_triangle.toml");
const FIG06: &str = include_str!("../../../../scenes/fig06_patch.toml");
const FIG07: &str = include_str!("../../../../scenes/fig07_pyramid.toml");
const FIG07_MARBLE: &str = include_str!("../../../../scenes/fig07_marble.toml");
const FIG08: &str = include_str!("../../../../scenes/fig08_bombing.toml");
const FIG08_TEXTURE: &str = include_str!("../../../../scenes/fig08_texture_bombing.toml");
const FIG18: &str = include_str!("../../../../scenes/fig18_affine_perspective.toml");
const FIG19_PROCEDURAL: &str = include_str!("../../../../scenes/fig19_procedural_plane.toml");
const FIG19: &str = include_str!("../../../../scenes/fig19_sphere_pole.toml");

pub const FIG01_GRADIENT: Figure = Figure {
    number: 1,
    name: "texture_gradient",
    section: "1",
    title: "Texture deformations: size, shape and density",
    caption: "One checkerboard: smaller with distance (size), bent around a cylinder (shape), \
              and repeated three times as often on the same square (density).",
    render: || one(FIG01),
};

pub const FIG02_MAPPING: Figure = Figure {
    number: 2,
    name: "texture_mapping",
    section: "1",
    title: "Texture mapping: texture space, object space, image space",
    caption: "Left, the texture in (u, v); middle, mapped onto a cylinder in object space; \
              right, image space: each pixel's (u, v) from the inverse mapping, shown as red = u \
              and green = v.",
    render: mapping,
};

pub const FIG05_TRIANGLE: Figure = Figure {
    number: 5,
    name: "triangle_parametrization",
    section: "1",
    title: "Parametrization for a triangle",
    caption: "Left, the texture with the (u, v) of the three vertices; right, the triangle, \
              whose points take (u, v) = a0 uv0 + a1 uv1 + a2 uv2 from their barycentric \
              coordinates.",
    render: triangle,
};

pub const FIG06_PATCH: Figure = Figure {
    number: 6,
    name: "patch_parametrization",
    section: "1",
    title: "Parametrization of a patch",
    caption: "A bicubic Bezier patch whose parameters (s, t) are used as the texture \
              coordinates (u, v): the texture on the left follows the patch's parameter lines.",
    render: patch,
};

pub const FIG07_PYRAMID: Figure = Figure {
    number: 7,
    name: "pyramid",
    section: "2.2",
    title: "Pyramid cone with solid wood texture",
    caption: "The seed's wood, a solid texture T(x, y, z) evaluated at each visible point in \
              object space: bands of x^2 + y^2 in light brown, dark brown and yellow, z \
              arbitrary, with a little Perlin noise added to the radius (Peachey).",
    render: || one(FIG07),
};

pub const FIG07_BAKED: Figure = Figure {
    number: 7,
    name: "baked_volume",
    section: "2",
    title: "A solid texture and the 3D raster texture baked from it",
    caption: "Left, the wood evaluated procedurally at each visible point; right, the same wood \
              baked into a 64 x 64 x 64 volume over the pyramid's box and read back at each \
              object-space point through the volume's 3D mip pyramid (trilinear on the two \
              levels the pixel's footprint spans): the rings keep their shape and soften to the \
              volume's resolution.",
    render: baked,
};

pub const FIG07_MARBLE_SPHERE: Figure = Figure {
    number: 7,
    name: "marble_sphere",
    section: "2.2",
    title: "Companion to Figure 7: a marble sphere",
    caption: "Perlin's marble, (1 + sin(10 x + 4 turbulence(p))) / 2 through a two-colour ramp, \
              a solid texture evaluated at each visible point in object space, Blinn-Phong lit.",
    render: || one(FIG07_MARBLE),
};

pub const FIG07_NOISE: Figure = Figure {
    number: 7,
    name: "noise_turbulence",
    section: "2.2",
    title: "Companion to Figure 7: noise, fBm and turbulence",
    caption: "Slices z = 0.5 of the functions the solid textures are built from, 8 units \
              across 192 pixels: Perlin's improved noise, fractional Brownian motion \
              (lacunarity 2, gain 1/2), turbulence (the sum of |noise(2^i p)| / 2^i) and the \
              marble stripes sin(3 x + 4 turbulence) it disturbs. Four octaves: a fifth \
              would put more than half a cycle in a pixel and alias.",
    render: noise_panel,
};

pub const FIG08_BOMBING: Figure = Figure {
    number: 8,
    name: "bombing",
    section: "2.2",
    title: "Bombing",
    caption: "A solid texture of spheres with random size and location (one chance per cubic \
              cell, drawn from a hash of the cell and a seed): cut out of a cube they give the \
              seed's Swiss cheese, the holes showing the far faces cut the same way; on the \
              sphere they keep their colours.",
    render: || one(FIG08),
};

pub const FIG08_TEXTURE_BOMBING: Figure = Figure {
    number: 8,
    name: "texture_bombing",
    section: "2.2",
    title: "Companion to Figure 8: texture bombing",
    caption: "Bombing in two dimensions (Glanville, GPU Gems ch. 20): a test card stamped at \
              a random offset in three quarters of the cells of uv space, each stamp sampled \
              with its own mip-mapped footprint; a point checks its own cell and the three \
              before it, since a stamp is smaller than a cell.",
    render: || one(FIG08_TEXTURE),
};

pub const FIG18_AFFINE: Figure = Figure {
    number: 18,
    name: "affine_vs_perspective",
    section: "3",
    title: "Affine versus perspective-correct texture mapping",
    caption: "The same square drawn as two triangles: left, affine mapping interpolates (u, v) \
              linearly on the screen and the checkerboard bends along the diagonal; right, \
              perspective-correct mapping (the seed's equation 1).",
    render: affine,
};

pub const FIG19_POLE: Figure = Figure {
    number: 19,
    name: "sphere_pole",
    section: "4",
    title: "Very fine structures at the pole of the sphere yield artifacts",
    caption: "A fine checkerboard on a uv sphere seen from above its pole, with every \
              real-time filter: nearest (moire where a pixel covers many texels), \
              trilinear mip-mapping (blurred where the footprint is long and thin, \
              towards the pole and the rim), aniso (probes along the footprint), ewa \
              (elliptical weighted average) and sat (summed-area table box).",
    render: pole,
};

pub const FIG19_PROCEDURAL_PLANE: Figure = Figure {
    number: 19,
    name: "procedural_plane",
    section: "2.2, 4",
    title: "Companion to Figure 19: anti-aliasing a procedural texture",
    caption: "A procedural checkerboard on a plane to the horizon: left, point sampled, \
              which aliases into moire where a pixel covers many squares; right, each pixel's \
              footprint box-filtered analytically (the square wave's integral is a triangle \
              wave), which fades to the mean grey instead.",
    render: procedural_plane,
};

fn procedural_plane() -> texkit::Result<Image<Rgba>> {
    let filtered = scene(FIG19_PROCEDURAL)?;
    let mut point = filtered.clone();
    for m in &mut point.materials {
        if let texkit::material::Source::Procedural(p) = &mut m.base_color.source {
            p.antialias = false;
        }
    }
    row(&[
        render(&point, Aov::Color, &|_, _| {})?,
        render(&filtered, Aov::Color, &|_, _| {})?,
    ])
}

fn scene(text: &str) -> texkit::Result<Scene> {
    super::loaded(text)
}

fn baked() -> texkit::Result<Image<Rgba>> {
    use texkit::material::{Source, VolumeFilter, VolumeSource};
    use texkit::texture::volume::Texture3D;
    let solid = super::loaded(FIG07)?;
    let mut volume = solid.clone();
    let (min, max) = (texkit::glam::Vec3::splat(-1.0), texkit::glam::Vec3::ONE);
    for m in &mut volume.materials {
        if let Source::Solid(wood) = m.base_color.source {
            volume
                .volumes
                .push(Texture3D::new(wood.bake_volume([64; 3], min, max)?));
            m.base_color.source = Source::Volume(VolumeSource {
                volume: volume.volumes.len() - 1,
                min,
                max,
                filter: VolumeFilter::Mipmapped,
            });
        }
    }
    row(&[
        render(&solid, Aov::Color, &|_, _| {})?,
        render(&volume, Aov::Color, &|_, _| {})?,
    ])
}

fn one(text: &str) -> texkit::Result<Image<Rgba>> {
    render(&scene(text)?, Aov::Color, &|_, _| {})
}

fn with_filter(mut s: Scene, f: Filter) -> Scene {
    for t in &mut s.textures {
        *t = t.clone().with_filter(f);
    }
    s
}

fn mapping() -> texkit::Result<Image<Rgba>> {
    let s = scene(FIG02)?;
    let uv = render(&s, Aov::Uv, &|_, _| {})?;
    let uv = uv.map(|c| {
        if c.a == 0.0 {
            Rgba::WHITE
        } else {
            Rgba::new(c.r.rem_euclid(1.0), c.g.rem_euclid(1.0), 0.0, 1.0)
        }
    });
    row(&[test_card(256)?, render(&s, Aov::Color, &|_, _| {})?, uv])
}

fn triangle() -> texkit::Result<Image<Rgba>> {
    let mut tex = test_card(256)?;
    let uv = [
        Vec2::new(0.1, 0.9),
        Vec2::new(0.9, 0.8),
        Vec2::new(0.4, 0.1),
    ];
    for k in 0..3 {
        draw_line(
            &mut tex,
            uv[k] * 256.0,
            uv[(k + 1) % 3] * 256.0,
            Rgba::BLACK,
        );
    }
    row(&[tex, one(FIG05)?])
}

fn patch() -> texkit::Result<Image<Rgba>> {
    let c = |r, g, b| Rgba::new(r, g, b, 1.0);
    let tex = checker_image(256, 8, c(0.95, 0.6, 0.1), c(0.1, 0.2, 0.5))?;
    row(&[tex, one(FIG06)?])
}

fn affine() -> texkit::Result<Image<Rgba>> {
    let mut a = scene(FIG18)?;
    a.output.interp = Interp::Affine;
    let p = scene(FIG18)?;
    row(&[
        render(&a, Aov::Color, &|_, _| {})?,
        render(&p, Aov::Color, &|_, _| {})?,
    ])
}

fn pole() -> texkit::Result<Image<Rgba>> {
    let s = scene(FIG19)?;
    let panels = [
        Filter::Nearest,
        Filter::Trilinear,
        Filter::Aniso,
        Filter::Ewa,
        Filter::Sat,
    ]
    .map(|f| render(&with_filter(s.clone(), f), Aov::Color, &|_, _| {}));
    row(&panels.into_iter().collect::<texkit::Result<Vec<_>>>()?)
}

fn noise_panel() -> texkit::Result<Image<Rgba>> {
    use texkit::glam::DVec3;
    use texkit::procedural::noise::{fbm, turbulence, Noise};
    const SIZE: u32 = 192;
    let n = Noise::improved();
    let slice = |f: &dyn Fn(DVec3) -> f64| {
        Image::from_fn(SIZE, SIZE, |x, y| {
            let p = DVec3::new(f64::from(x), f64::from(y), 0.0) * (8.0 / f64::from(SIZE))
                + DVec3::new(0.0, 0.0, 0.5);
            let v = f(p).clamp(0.0, 1.0) as f32;
            Rgba::new(v, v, v, 1.0)
        })
    };
    row(&[
        slice(&|p| 0.5 + 0.5 * n.value(p))?,
        slice(&|p| 0.5 + 0.5 * fbm(&n, p, 4, 2.0, 0.5))?,
        slice(&|p| turbulence(&n, p, 4))?,
        slice(&|p| 0.5 + 0.5 * (3.0 * p.x + 4.0 * turbulence(&n, p, 4)).sin())?,
    ])
}
