//! Figures of the seed's section 2.3 (environment mapping), from the room
//! of `scenes/fig09_reflection.toml`.

use texkit::envmap::EnvKind;
use texkit::envmap::Generate;
use texkit::glam::Vec3;
use texkit::render::environments::{generate, readers};
use texkit::{render, Aov, Image, Lighting, Rgba, Scene};

use super::{row, Figure};

const FIG09: &str = include_str!("../../../../scenes/fig09_reflection.toml");

pub const FIG09_REFLECTION: Figure = Figure {
    number: 9,
    name: "environment_reflection",
    section: "2.3",
    title: "Environment mapping: a reflective surface in its environment",
    caption: "A mirror sphere in a room. Its environment is a cube map made by rendering the \
              room six times from the sphere's centre (the sphere left out); each pixel looks up \
              the reflected view ray, filtered by the ray's derivatives, so the sphere's rim, \
              where the reflection turns fastest, does not alias.",
    render: reflection,
};

pub const FIG09_DIFFUSE: Figure = Figure {
    number: 9,
    name: "diffuse_and_mirror",
    section: "2.3",
    title: "Diffuse and mirror surfaces under one environment",
    caption: "The same sphere and room map: left, a mirror (the environment along the \
              reflected ray); right, a diffuse white surface lit by the low-pass filtered map \
              (irradiance from nine spherical harmonics, Ramamoorthi & Hanrahan 2001), which \
              shows the room's brightness and colour by direction and nothing sharper.",
    render: diffuse_and_mirror,
};

pub const FIG10_GENERATION: Figure = Figure {
    number: 10,
    name: "environment_generation",
    section: "2.3",
    title: "Environment map generation for cube and cylinder maps",
    caption: "Two maps of the room made from the sphere's centre: left, the cube map from six \
              90-degree perspective renders, unfolded as a cross seen from inside (-z in the \
              middle); right, the cylinder map from one viewing ray a texel (no reflected rays), \
              cast through a BVH, covering elevations of +-45 degrees.",
    render: generation,
};

fn room() -> texkit::Result<Scene> {
    super::loaded(FIG09)
}

fn reflection() -> texkit::Result<Image<Rgba>> {
    render(&room()?, Aov::Color, &|_, _| {})
}

fn diffuse_and_mirror() -> texkit::Result<Image<Rgba>> {
    let mut s = room()?;
    s.output.width = 240;
    s.output.height = 240;
    s.camera.position = Vec3::new(0.0, 1.3, 2.4);
    s.camera.look_at = Vec3::new(0.0, 0.8, 0.0);
    s.camera.fov_y = 45.0;
    let mirror = render(&s, Aov::Color, &|_, _| {})?;
    let sphere = s.objects[0].material;
    let m = &mut s.materials[sphere];
    m.diffuse_env = m.reflect.take().map(|r| r.environment);
    m.lighting = Lighting::Unlit;
    let diffuse = render(&s, Aov::Color, &|_, _| {})?;
    row(&[mirror, diffuse])
}

fn generation() -> texkit::Result<Image<Rgba>> {
    let s = room()?;
    let center = Vec3::new(0.0, 0.8, 0.0);
    let exclude = readers(&s, 0);
    let cube = generate(
        &s,
        Generate {
            kind: EnvKind::Cube,
            center,
            size: 96,
        },
        &exclude,
    )?;
    let cylinder = generate(
        &s,
        Generate {
            kind: EnvKind::Cylinder,
            center,
            size: 192,
        },
        &exclude,
    )?;
    row(&[cube.to_image(), cylinder.to_image()])
}
