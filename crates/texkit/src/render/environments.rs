//! Environment maps made from a scene (seed section 2.3, Figure 10), seen
//! from a centre point with the objects being mapped left out:
//!
//! - cube: six 90-degree perspective renders with the scanline renderer,
//!   one a face, each turned to the face's orientation;
//! - sphere, cylinder, latlong: one viewing ray a texel from the centre
//!   (no reflected rays), the nearest hit found through a BVH (`obvhs`,
//!   PLOC build) and shaded as the renderer shades fragments, with the
//!   texel's ray differentials as its texture footprint.
//!
//! Materials that read an environment not yet available (a map being made,
//! or one made after it) render without that environment, so maps never
//! recurse. Rays that hit nothing see the scene's background.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::frame::Hit;
use super::raytrace::SceneBvh;
use super::shade::{shade_hits, Shading};
use crate::color::Rgba;
use crate::envmap::{cube, texel_directions, CubeMap, EnvCoord, EnvKind, EnvironmentMap, Generate};
use crate::error::{Error, Result};
use crate::image::Image;
use crate::render;
use crate::scene::{opaque, Camera, PendingEnvironment, Scene};
use crate::texture::FilterOptions;

/// Makes the environment maps `scene` asks to be made from itself
/// (`generate = { ... }` in a scene file) that a colour render reads, in
/// index order, each seeing the scene with the maps before it; see
/// [`bake_environments_for`]. `Scene::load` only parses; `texkit render`,
/// Python and the playground call this before the first frame.
pub fn bake_environments(scene: &mut Scene) -> Result<Vec<String>> {
    bake_environments_for(scene, render::Aov::Color)
}

/// [`bake_environments`] for renders of `aov`: a map to make that nothing
/// reads (no object's material, not the background, or an AOV other than
/// colour, which reads no environment) is not made. It keeps its index
/// with a one-texel transparent map in its place, and its name is returned
/// for the caller to say so. On an error the maps before the failing one
/// are made.
pub fn bake_environments_for(scene: &mut Scene, aov: render::Aov) -> Result<Vec<String>> {
    let mut skipped = Vec::new();
    while !scene.pending_environments.is_empty() {
        let k = scene.environments.len();
        let map = match scene.pending_environments.remove(0) {
            PendingEnvironment::Loaded(map) => map,
            PendingEnvironment::Generate { name, .. } if !is_read(scene, k, aov) => {
                skipped.push(name);
                EnvironmentMap::from_fn(EnvKind::LatLong, 1, |_| Rgba::TRANSPARENT)?
            }
            PendingEnvironment::Generate {
                name,
                generate: g,
                filter,
            } => bake(scene, g, filter)
                .map_err(|err| err.in_scene(&format!("environment '{name}'")))?,
        };
        scene.environments.push(map);
    }
    Ok(skipped)
}

/// Whether a render of `aov` reads environment `k`: the background, or the
/// material of some object (which a later map's making may also see).
fn is_read(scene: &Scene, k: usize, aov: render::Aov) -> bool {
    aov == render::Aov::Color
        && (scene.output.environment == Some(k)
            || scene
                .objects
                .iter()
                .any(|o| scene.materials[o.material].environments().any(|e| e == k)))
}

/// The next environment, made from `scene` as it stands: materials and the
/// background read only the environments before it.
fn bake(scene: &Scene, g: Generate, filter: Option<FilterOptions>) -> Result<EnvironmentMap> {
    let k = scene.environments.len();
    let exclude = readers(scene, k);
    let mut s = scene.clone();
    s.pending_environments.clear();
    for m in &mut s.materials {
        m.reflect = m.reflect.filter(|r| r.environment < k);
        m.diffuse_env = m.diffuse_env.filter(|&d| d < k);
    }
    s.output.environment = s.output.environment.filter(|&d| d < k);
    let map = generate(&s, g, &exclude)?;
    match filter {
        Some(f) => map.with_filter(f),
        None => Ok(map),
    }
}

/// The map of `scene` seen from `g.center`, without the objects in
/// `exclude` (indices into `scene.objects`).
pub fn generate(scene: &Scene, g: Generate, exclude: &[usize]) -> Result<EnvironmentMap> {
    if !g.center.is_finite() {
        return Err(Error::invalid_environment(
            "environment center",
            "it must be a finite point",
        ));
    }
    crate::envmap::check_size(g.kind, g.size)?;
    let mut s = scene.clone();
    s.objects = scene
        .objects
        .iter()
        .enumerate()
        .filter(|(i, _)| !exclude.contains(i))
        .map(|(_, o)| o.clone())
        .collect();
    render::check(&s)?;
    match g.kind {
        EnvKind::Cube => cube_map(&s, g),
        kind => {
            let dirs = texel_directions(kind, g.size)?;
            let texels = cast(&s, g.center, &dirs)?;
            let img = Image::from_vec(dirs.width(), dirs.height(), texels)?;
            EnvironmentMap::from_image(img, kind)
        }
    }
}

/// The objects of `scene` that read environment `e` (the objects its map
/// is made for, left out of it).
#[must_use]
pub fn readers(scene: &Scene, e: usize) -> Vec<usize> {
    scene
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| scene.materials[o.material].environments().any(|x| x == e))
        .map(|(i, _)| i)
        .collect()
}

fn cube_map(scene: &Scene, g: Generate) -> Result<EnvironmentMap> {
    let n = g.size;
    let mut faces = Vec::with_capacity(6);
    let work = crate::progress::Work::new("environment faces", 6);
    for f in 0..6 {
        let at = |u: f32, v: f32| cube::direction(f, Vec2::new(u, v));
        let forward = at(0.5, 0.5);
        let (right, up) = (at(1.0, 0.5) - forward, at(0.5, 0.0) - forward);
        let mut s = scene.clone();
        s.camera = Camera {
            position: g.center,
            look_at: g.center + forward,
            up,
            fov_y: 90.0,
        };
        s.output.width = n;
        s.output.height = n;
        let img = render::render(&s, render::Aov::Color, &|_, _| {})?;
        work.add(1);
        // The camera's right is forward x up; OpenGL's faces are mirrored
        // relative to it, as seen from inside.
        let mirrored = forward.cross(up).dot(right) < 0.0;
        faces.push(if mirrored {
            Image::from_fn(n, n, |i, j| img.get(n - 1 - i, j))?
        } else {
            img
        });
    }
    let faces: [Image<Rgba>; 6] = faces.try_into().expect("six faces");
    Ok(EnvironmentMap::from_cube(CubeMap::from_faces(faces)?))
}

/// One shaded viewing ray from `center` along each direction of `dirs`.
fn cast(scene: &Scene, center: Vec3, dirs: &Image<Vec3>) -> Result<Vec<Rgba>> {
    let (w, h) = (dirs.width(), dirs.height());
    let background = |d: Vec3, dx: Vec3, dy: Vec3| match scene.output.environment {
        Some(e) => {
            let c = scene.environments[e].sample(EnvCoord { dir: d, dx, dy });
            Rgba::new(c.r, c.g, c.b, 1.0)
        }
        None => opaque(scene.output.background),
    };
    let bvh = SceneBvh::of(scene);
    let shading = Shading::new(scene);
    let work = crate::progress::Work::new("environment rays", u64::from(h));
    let rows: Vec<Vec<Rgba>> = (0..h)
        .into_par_iter()
        .map(|y| {
            work.add(1);
            let mut hits = Vec::new();
            let mut row = vec![Rgba::TRANSPARENT; w as usize];
            let mut missed = Vec::new();
            for x in 0..w {
                let d = dirs.get(x, y);
                let at = |a: u32, b: u32| dirs.get(a.min(w - 1), b.min(h - 1));
                let dx = (at(x + 1, y) - dirs.get(x.saturating_sub(1), y)) * 0.5;
                let dy = (at(x, y + 1) - dirs.get(x, y.saturating_sub(1))) * 0.5;
                let ray = EnvCoord { dir: d, dx, dy };
                match bvh.as_ref().and_then(|b| b.nearest(center, d)) {
                    Some((object, triangle, t)) => hits.push((
                        x,
                        Hit {
                            object,
                            triangle,
                            origin: center,
                            ray,
                            t,
                        },
                    )),
                    None => missed.push((x, background(d, dx, dy))),
                }
            }
            let (xs, hits): (Vec<u32>, Vec<Hit>) = hits.into_iter().unzip();
            for (x, c) in xs.into_iter().zip(shade_hits(&shading, center, &hits)) {
                row[x as usize] = c;
            }
            for (x, c) in missed {
                row[x as usize] = c;
            }
            row
        })
        .collect();
    Ok(rows.into_iter().flatten().collect())
}
