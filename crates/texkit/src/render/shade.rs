//! Shading: the surface-detail stage, material channels (texture lookups
//! batched per texture), lighting (unlit, Lambert, Blinn-Phong, shadows),
//! environment light and reflections, emission and the alpha mode, for a
//! batch of fragments; and the same for ray hits (maps made by ray casting).

use glam::{Mat4, Vec3, Vec4};

use super::channels;
use super::direct;
use super::fragments::{base_lookup, hit_fragment};
use super::frame::{Aov, Fragment, Hit};
use super::raytrace::SceneBvh;
use crate::color::Rgba;
use crate::envmap::EnvCoord;
use crate::material::shininess;
use crate::material::{AlphaMode, Lighting, Material};
use crate::scene::{Light, Scene};
use crate::surface;
use crate::surface::DetailKind;
use crate::texture::{level_of_detail, TexCoord};

/// What shading needs beyond the fragments: the scene, object-to-world
/// inverses (solid textures) and, with `shadows`, the scene's BVH.
pub(super) struct Shading<'a> {
    pub scene: &'a Scene,
    pub(super) to_object: Vec<Mat4>,
    pub(super) occluders: Option<SceneBvh>,
    /// The materials shaded without fragment records.
    pub(super) direct: Option<direct::Direct<'a>>,
}

impl<'a> Shading<'a> {
    pub(super) fn new(scene: &'a Scene) -> Self {
        Shading {
            scene,
            to_object: scene
                .objects
                .iter()
                .map(|o| o.transform.inverse())
                .collect(),
            occluders: scene.output.shadows.then(|| SceneBvh::of(scene)).flatten(),
            direct: direct::Direct::new(scene),
        }
    }

    /// The direct path, for colour renders without texture supersampling.
    pub(super) fn direct(&self, aov: Aov, inner: u32) -> Option<&direct::Direct<'a>> {
        self.direct
            .as_ref()
            .filter(|_| aov == Aov::Color && inner == 1)
    }
}

/// Shades ray hits as the renderer shades fragments, seen from `eye`; the
/// texture footprints are the rays' differentials (Igehy 1999) carried onto
/// each triangle's plane.
pub(super) fn shade_hits(shading: &Shading, eye: Vec3, hits: &[Hit]) -> Vec<Rgba> {
    let frags: Vec<Fragment> = hits
        .iter()
        .enumerate()
        .map(|(k, h)| hit_fragment(shading.scene, eye, k, h))
        .collect();
    shade(shading, eye, &frags, Aov::Color)
}

/// The surface-detail stage at fragment `f`, in the height and normal
/// maps' uv (`d.transform`), with the moved uv carried back to the
/// surface's.
pub(super) fn detail(
    d: &surface::Detail,
    scene: &Scene,
    f: &Fragment,
    eye: Vec3,
) -> surface::Surface {
    if d.transform.is_identity() {
        return surface::apply(d, &scene.textures, &site(f, eye));
    }
    let c = d.transform.apply(TexCoord::new(f.uv, f.dx, f.dy));
    let mut at = site(f, eye);
    (at.uv, at.dx, at.dy) = (c.uv, c.dx, c.dy);
    // A mesh's tangents follow its own uv: the frame comes from the
    // transformed derivatives instead.
    at.tangent = None;
    let mut s = surface::apply(d, &scene.textures, &at);
    s.uv = d.transform.unapply(s.uv);
    s
}

/// What the surface-detail stage reads of a fragment.
pub(super) fn site(f: &Fragment, eye: Vec3) -> surface::Site {
    surface::Site {
        uv: f.uv,
        dx: f.dx,
        dy: f.dy,
        position: f.position,
        dpdx: f.dpdx,
        dpdy: f.dpdy,
        normal: facing(f.normal, eye - f.position),
        tangent: (f.tangent.truncate().length_squared() > 0.0).then_some(f.tangent),
        eye,
    }
}

/// Shades fragments: the AOVs' data directly; colour through surface
/// detail, channels (texture lookups batched per texture) and lighting.
pub(super) fn shade(shading: &Shading, eye: Vec3, frags: &[Fragment], aov: Aov) -> Vec<Rgba> {
    let scene = shading.scene;
    match aov {
        Aov::Uv => frags
            .iter()
            .map(|f| {
                let d = base_lookup(scene, f).map_or(0.0, |(tex, dx, dy, size)| {
                    level_of_detail(dx, dy, size, tex.filter().lod).clamp(-32.0, 32.0)
                });
                Rgba::new(f.uv.x, f.uv.y, d, 1.0)
            })
            .collect(),
        Aov::Depth => frags
            .iter()
            .map(|f| Rgba::new(f.depth, f.depth, f.depth, 1.0))
            .collect(),
        Aov::Normal => frags
            .iter()
            .map(|f| Rgba::new(f.normal.x, f.normal.y, f.normal.z, 1.0))
            .collect(),
        Aov::UvDa => frags
            .iter()
            .map(|f| Rgba::new(f.dx.x, f.dy.x, f.dx.y, f.dy.y))
            .collect(),
        Aov::Color => colour(shading, eye, frags),
    }
}

/// The shaded colours of fragments.
fn colour(shading: &Shading, eye: Vec3, frags: &[Fragment]) -> Vec<Rgba> {
    let scene = shading.scene;
    // Surface detail first: it moves uv (parallax, relief) and the normal.
    let detailed: Vec<Option<surface::Surface>> = frags
        .iter()
        .map(|f| {
            let d = &scene.materials[f.material as usize].detail;
            (d.kind != DetailKind::None && d.kind != DetailKind::Displace)
                .then(|| detail(d, scene, f, eye))
        })
        .collect();
    let moved: Vec<Fragment>;
    let frags = if detailed.iter().any(Option::is_some) {
        moved = frags
            .iter()
            .zip(&detailed)
            .map(|(f, d)| match d {
                Some(s) => Fragment {
                    uv: s.uv,
                    normal: s.normal,
                    ..*f
                },
                None => *f,
            })
            .collect();
        &moved[..]
    } else {
        frags
    };
    let ch = Channels::of(shading, frags);
    let mirrored = reflections(scene, eye, frags, ch.gloss.as_deref());
    frags
        .iter()
        .enumerate()
        .zip(mirrored)
        .zip(&detailed)
        .map(|(((k, f), mirror), detail)| {
            let m = &scene.materials[f.material as usize];
            let b = ch.base[k];
            let shadow = |dir: Vec3, distance: f32| {
                let detail = match detail {
                    Some(s) => {
                        s.shadow
                            .visibility(dir, &scene.textures, &scene.horizon_maps, &m.detail)
                    }
                    None => 1.0,
                };
                match &shading.occluders {
                    Some(b) if detail > 0.0 => {
                        let n = facing(f.normal, dir);
                        let origin = f.position + n * b.epsilon;
                        if b.occluded(origin, dir, distance - 2.0 * b.epsilon) {
                            0.0
                        } else {
                            detail
                        }
                    }
                    _ => detail,
                }
            };
            let exponent = ch.gloss.as_ref().map_or(0.0, |g| shininess(g[k]));
            let mut c = light(m, b.truncate(), f, eye, &scene.lights, &shadow, exponent);
            if let Some(e) = m.diffuse_env {
                let n = facing(f.normal, eye - f.position);
                let diffuse = b.truncate()
                    * scene.environments[e].sh9().irradiance(n)
                    * std::f32::consts::FRAC_1_PI;
                c = if m.lighting == Lighting::Unlit {
                    diffuse
                } else {
                    c + diffuse
                };
            }
            if let Some(r) = &ch.reflectivity {
                let r = r[k].clamp(0.0, 1.0);
                c = c * (1.0 - r) + mirror * r;
            }
            if let Some(e) = &ch.emission {
                c += e[k].truncate();
            }
            let alpha = match (m.alpha_mode, &ch.opacity) {
                (AlphaMode::Mask, Some(o)) => f32::from(u8::from(o[k] >= m.alpha_cutoff)),
                (AlphaMode::Blend, Some(o)) => o[k].clamp(0.0, 1.0),
                _ => 1.0,
            };
            Rgba::new(c.x, c.y, c.z, alpha)
        })
        .collect()
}

/// A batch's material channels: constants directly, each raster texture
/// in one batch; `None` where no fragment's material needs the channel.
struct Channels {
    base: Vec<Vec4>,
    opacity: Option<Vec<f32>>,
    gloss: Option<Vec<f32>>,
    emission: Option<Vec<Vec4>>,
    reflectivity: Option<Vec<f32>>,
}

impl Channels {
    fn of(shading: &Shading, frags: &[Fragment]) -> Self {
        let (scene, to_object) = (shading.scene, &shading.to_object[..]);
        let material = |f: &Fragment| &scene.materials[f.material as usize];
        let any = |p: &dyn Fn(&Material) -> bool| frags.iter().any(|f| p(material(f)));
        let base = channels::eval(scene, to_object, frags, Vec4::ONE, |m| Some(&m.base_color));
        let opacity = any(&Material::is_layered).then(|| {
            let own = channels::eval_scalar(scene, to_object, frags, 0.0, |m| m.opacity.as_ref());
            frags
                .iter()
                .zip(own)
                .zip(&base)
                .map(|((f, o), b)| {
                    if material(f).opacity.is_some() {
                        o
                    } else {
                        b.w
                    }
                })
                .collect::<Vec<f32>>()
        });
        let glossy = |m: &Material| m.lighting == Lighting::Phong || m.reflect.is_some();
        let gloss = any(&glossy).then(|| {
            channels::eval_scalar(scene, to_object, frags, 1.0, |m| {
                glossy(m).then_some(&m.gloss)
            })
        });
        let emission = any(&|m| m.emission.constant_value() != Some(Vec4::ZERO))
            .then(|| channels::eval(scene, to_object, frags, Vec4::ZERO, |m| Some(&m.emission)));
        let reflectivity = any(&|m| m.reflect.is_some()).then(|| {
            channels::eval_scalar(scene, to_object, frags, 0.0, |m| {
                m.reflect.as_ref().map(|r| &r.reflectivity)
            })
        });
        Channels {
            base,
            opacity,
            gloss,
            emission,
            reflectivity,
        }
    }
}

/// The normal turned towards `view` (surfaces are two-sided).
pub(super) fn facing(n: Vec3, view: Vec3) -> Vec3 {
    if n.dot(view) < 0.0 {
        -n
    } else {
        n
    }
}

/// The environment along each mirror fragment's reflected view ray (zero
/// for the others), one batch per environment. The ray's derivatives are
/// the chain rule of r = d - 2 (d . n) n through those of the view
/// direction d and the unit normal n, so curved mirrors filter their
/// reflections.
///
/// A glossy material (gloss g < 1) widens the footprint to at least the
/// lobe width a = (1 - g)^2 radians on each axis, so the environment's
/// pyramid supplies the pre-filtered level.
pub(super) fn reflections(
    scene: &Scene,
    eye: Vec3,
    frags: &[Fragment],
    gloss: Option<&[f32]>,
) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; frags.len()];
    for (e, env) in scene.environments.iter().enumerate() {
        let which: Vec<usize> = (0..frags.len())
            .filter(|&k| {
                scene.materials[frags[k].material as usize]
                    .reflect
                    .is_some_and(|r| r.environment == e)
            })
            .collect();
        if which.is_empty() {
            continue;
        }
        let coords: Vec<EnvCoord> = which
            .iter()
            .map(|&k| {
                let f = &frags[k];
                let to = f.position - eye;
                let len = to.length().max(1e-30);
                let d = to / len;
                let unit = |dp: Vec3| (dp - d * d.dot(dp)) / len;
                let (ddx, ddy) = (unit(f.dpdx), unit(f.dpdy));
                let flip = if f.normal.dot(d) > 0.0 { -1.0 } else { 1.0 };
                let (n, dnx, dny) = (f.normal * flip, f.dndx * flip, f.dndy * flip);
                let dn = d.dot(n);
                let reflect_d =
                    |dd: Vec3, dnn: Vec3| dd - 2.0 * ((dd.dot(n) + d.dot(dnn)) * n + dn * dnn);
                let dir = d - 2.0 * dn * n;
                let (mut dx, mut dy) = (reflect_d(ddx, dnx), reflect_d(ddy, dny));
                let width = gloss.map_or(0.0, |g| {
                    if g[k] < 1.0 {
                        crate::material::lobe_width(g[k])
                    } else {
                        0.0
                    }
                });
                if width > 0.0 {
                    (dx, dy) = widen(dir, dx, dy, width);
                }
                EnvCoord { dir, dx, dy }
            })
            .collect();
        let mut seen = vec![Rgba::TRANSPARENT; coords.len()];
        env.sample_many(&coords, &mut seen).expect("lengths match");
        for (&k, c) in which.iter().zip(seen) {
            out[k] = c.to_vec4().truncate();
        }
    }
    out
}

/// Derivatives `dx`, `dy` of direction `dir` lengthened to at least
/// `width` (a glossy lobe's spread); a zero one takes a direction
/// perpendicular to `dir`. Out of line: inlined into the reflection loop,
/// it sent LLVM's x86 shuffle combiner into minutes of work.
#[inline(never)]
pub(super) fn widen(dir: Vec3, dx: Vec3, dy: Vec3, width: f32) -> (Vec3, Vec3) {
    let (t1, t2) = dir.normalize_or_zero().any_orthonormal_pair();
    let at_least = |v: Vec3, fallback: Vec3| {
        let len = v.length();
        if len >= width {
            v
        } else if len > 0.0 {
            v * (width / len)
        } else {
            fallback * width
        }
    };
    (at_least(dx, t1), at_least(dy, t2))
}

/// The lighting models of [`Material`].
pub(super) fn light(
    m: &Material,
    base: Vec3,
    f: &Fragment,
    eye: Vec3,
    lights: &[Light],
    shadow: &dyn Fn(Vec3, f32) -> f32,
    shininess: f32,
) -> Vec3 {
    if m.lighting == Lighting::Unlit {
        return base;
    }
    let view = (eye - f.position).normalize_or_zero();
    let n = facing(f.normal, view);
    let mut c = Vec3::ZERO;
    for l in lights {
        let (dir, radiance, distance) = match *l {
            Light::Ambient { color } => {
                c += base * color;
                continue;
            }
            Light::Directional { direction, color } => {
                (-direction.normalize_or_zero(), color, f32::INFINITY)
            }
            Light::Point { position, color } => {
                let d = position - f.position;
                (
                    d.normalize_or_zero(),
                    color / d.length_squared().max(1e-12),
                    d.length(),
                )
            }
        };
        let ndl = n.dot(dir);
        if ndl <= 0.0 {
            continue;
        }
        let radiance = radiance * shadow(dir, distance);
        c += base * radiance * ndl;
        if m.lighting == Lighting::Phong {
            let half = (dir + view).normalize_or_zero();
            c += m.specular * radiance * n.dot(half).max(0.0).powf(shininess);
        }
    }
    c
}
