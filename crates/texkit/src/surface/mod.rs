//! Surface detail (seed sections 2.4 to 2.7): a height field or normal map
//! changes a fragment's normal (bump, normal maps), its texture coordinate
//! (parallax, parallax occlusion, relief) and how much light reaches it
//! (horizon maps, relief self-shadowing), before the base colour is looked
//! up and the fragment lit. `displace` is the ground truth they are judged
//! by: the height field as real geometry ([`displace`]).
//!
//! Material settings ([`Detail`]) and their defaults: `height` (a texture,
//! R channel, 1 at the surface and 0 deepest), `height_scale` 0.05 (the
//! depth at h = 0 in uv units: 0.05 of the texture's width), `normal_map`
//! (used for the normal instead of the height's gradient when given),
//! `normal_scale` 1, `steps` 16 linear and 6 binary (relief; POM takes the
//! linear count), `self_shadow` true (relief), `offset_limiting` false
//! (parallax).

pub mod bump;
pub mod displace;
pub mod frame;
pub mod height;
pub mod horizon;
pub mod normal_map;
pub mod parallax;
pub mod relief;

use glam::{Vec2, Vec3, Vec4};

pub use frame::Frame;
pub use horizon::HorizonMap;

use crate::names::names;
use crate::texture::{TexCoord, Texture2D, WrapMode};
use height::Heights;
use relief::Hit;

/// Which surface-detail technique a material uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum DetailKind {
    /// None.
    #[default]
    None,
    /// Bump mapping (Blinn 1978): the normal from the height's gradient.
    Bump,
    /// A tangent-space normal map.
    Normal,
    /// Bump mapping with horizon-map shadows (Max 1988).
    Horizon,
    /// Parallax mapping (Kaneko et al. 2001).
    Parallax,
    /// Parallax occlusion mapping: a layered search.
    Pom,
    /// Relief mapping (Policarpo et al. 2005): linear and binary search.
    Relief,
    /// The height field as tessellated, displaced geometry.
    Displace,
}

names!(DetailKind, "surface detail", {
    None => "none", Bump => "bump", Normal => "normal", Horizon => "horizon",
    Parallax => "parallax", Pom => "pom", Relief => "relief", Displace => "displace"
});

/// A material's surface detail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detail {
    /// The technique.
    pub kind: DetailKind,
    /// Height texture (index into the scene's textures).
    pub height: Option<usize>,
    /// Depth of h = 0 below the surface, in uv units.
    pub height_scale: f32,
    /// Normal-map texture (index into the scene's textures).
    pub normal_map: Option<usize>,
    /// Scale of the normal map's x and y.
    pub normal_scale: f32,
    /// Linear-search steps (relief, POM, relief shadows).
    pub linear_steps: u32,
    /// Binary-search steps (relief).
    pub binary_steps: u32,
    /// Relief self-shadowing.
    pub self_shadow: bool,
    /// Welsh's offset limiting for parallax.
    pub offset_limiting: bool,
    /// Horizon map (index into the scene's horizon maps) for `horizon`.
    pub horizon: Option<usize>,
    /// The uv transform the height and normal maps are read through.
    pub transform: crate::texture::UvTransform,
}

impl Default for Detail {
    fn default() -> Self {
        Detail {
            kind: DetailKind::None,
            height: None,
            height_scale: 0.05,
            normal_map: None,
            normal_scale: 1.0,
            linear_steps: 16,
            binary_steps: 6,
            self_shadow: true,
            offset_limiting: false,
            horizon: None,
            transform: crate::texture::UvTransform::IDENTITY,
        }
    }
}

/// Largest `linear_steps` or `binary_steps`.
pub const MAX_STEPS: u32 = 256;

/// Checks a detail's settings against `textures` and `horizons` counts.
pub fn check(d: &Detail, textures: usize, horizons: usize) -> crate::error::Result<()> {
    use crate::error::Error;
    let kind = d.kind;
    for (what, index, count) in [
        ("height", d.height, textures),
        ("normal_map", d.normal_map, textures),
        ("horizon map", d.horizon, horizons),
    ] {
        if let Some(i) = index.filter(|&i| i >= count) {
            return Err(Error::invalid(
                "surface detail",
                format!("{what} {i} of {count}"),
            ));
        }
    }
    let needs_height = !matches!(kind, DetailKind::None | DetailKind::Normal);
    if needs_height && d.height.is_none() {
        return Err(Error::invalid(
            "surface detail",
            format!("'{kind}' needs a height texture"),
        ));
    }
    if kind == DetailKind::Normal && d.normal_map.is_none() {
        return Err(Error::invalid(
            "surface detail",
            "'normal' needs a normal_map texture",
        ));
    }
    if kind == DetailKind::Horizon && d.horizon.is_none() {
        return Err(Error::invalid(
            "surface detail",
            "'horizon' needs a horizon map (HorizonMap::build of the height)",
        ));
    }
    if !(d.height_scale.is_finite() && d.height_scale >= 0.0 && d.normal_scale.is_finite()) {
        return Err(Error::invalid(
            "surface detail",
            format!(
                "height_scale {} and normal_scale {}; expected finite numbers, height_scale >= 0",
                d.height_scale, d.normal_scale
            ),
        ));
    }
    for (what, n) in [("linear", d.linear_steps), ("binary", d.binary_steps)] {
        if !(1..=MAX_STEPS).contains(&n) {
            return Err(Error::invalid(
                "surface detail",
                format!("{what} steps {n}; expected 1 to {MAX_STEPS}"),
            ));
        }
    }
    Ok(())
}

/// What the detail stage needs of a fragment.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Site {
    pub uv: Vec2,
    pub dx: Vec2,
    pub dy: Vec2,
    pub position: Vec3,
    pub dpdx: Vec3,
    pub dpdy: Vec3,
    pub normal: Vec3,
    /// The mesh's tangent (xyz, handedness), if it has tangents.
    pub tangent: Option<Vec4>,
    pub eye: Vec3,
}

/// How light reaches a detailed fragment.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Shadow {
    /// Fully.
    None,
    /// Through a horizon map.
    Horizon {
        map: usize,
        at: TexCoord,
        frame: Frame,
    },
    /// Past the relief between the hit and the surface.
    Relief {
        hit: Hit,
        frame: Frame,
        height: usize,
        dx: Vec2,
        dy: Vec2,
    },
}

/// The detail stage's result for one fragment.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Surface {
    pub uv: Vec2,
    pub normal: Vec3,
    pub shadow: Shadow,
    /// The fragment is not on the surface (a relief silhouette).
    pub discard: bool,
}

/// Applies `d` to fragment `s`.
pub(crate) fn apply(d: &Detail, textures: &[Texture2D], s: &Site) -> Surface {
    let plain = Surface {
        uv: s.uv,
        normal: s.normal,
        shadow: Shadow::None,
        discard: false,
    };
    let Some(frame) = Frame::new(s.dpdx, s.dpdy, s.dx, s.dy, s.normal) else {
        return plain;
    };
    let heights = d.height.map(|t| Heights {
        texture: &textures[t],
        dx: s.dx,
        dy: s.dy,
    });
    let k = d.height_scale;
    let view = frame.to_texture(s.eye - s.position);
    // The normal at a (possibly shifted) uv: the normal map's, else the
    // height's bump normal.
    let normal_at = |uv: Vec2| -> Vec3 {
        if let Some(t) = d.normal_map {
            let c = textures[t]
                .sample_deferred_one(TexCoord::new(uv, s.dx, s.dy))
                .to_vec4()
                .truncate();
            normal_map::perturbed(
                c,
                d.normal_scale,
                frame.n,
                s.tangent.unwrap_or_else(|| frame_tangent(&frame)),
            )
        } else if let Some(h) = &heights {
            bump::bumped(&frame, k, bump::gradient(h, uv))
        } else {
            frame.n
        }
    };
    match d.kind {
        DetailKind::None | DetailKind::Displace => plain,
        DetailKind::Bump | DetailKind::Normal => Surface {
            normal: normal_at(s.uv),
            ..plain
        },
        DetailKind::Horizon => Surface {
            normal: normal_at(s.uv),
            shadow: match d.horizon {
                Some(map) => Shadow::Horizon {
                    map,
                    at: TexCoord::new(s.uv, s.dx, s.dy),
                    frame,
                },
                None => Shadow::None,
            },
            ..plain
        },
        DetailKind::Parallax | DetailKind::Pom | DetailKind::Relief => {
            let Some(h) = &heights else {
                return Surface {
                    normal: normal_at(s.uv),
                    ..plain
                };
            };
            let (uv, hit) = match d.kind {
                DetailKind::Parallax => (
                    parallax::parallax(h, s.uv, view, k, d.offset_limiting),
                    None,
                ),
                DetailKind::Pom => {
                    let (uv, depth) = parallax::occlusion(h, s.uv, view, k, d.linear_steps);
                    (uv, Some(Hit { uv, depth }))
                }
                _ => {
                    let hit =
                        relief::search(h, s.uv, view, k, d.linear_steps, d.binary_steps, None);
                    (hit.uv, Some(hit))
                }
            };
            let discard = d.kind == DetailKind::Relief && leaves(h.texture, uv);
            let shadow = match (d.kind, hit, d.height) {
                (DetailKind::Relief, Some(hit), Some(height)) if d.self_shadow => Shadow::Relief {
                    hit,
                    frame,
                    height,
                    dx: s.dx,
                    dy: s.dy,
                },
                _ => Shadow::None,
            };
            Surface {
                uv,
                normal: normal_at(uv),
                shadow,
                discard,
            }
        }
    }
}

/// The frame's tangent for normal maps: dp/du, handedness so that the
/// bitangent points up the image (towards decreasing v).
fn frame_tangent(f: &Frame) -> Vec4 {
    let t = f.pu.normalize_or_zero();
    let w = if f.n.cross(t).dot(-f.pv) < 0.0 {
        -1.0
    } else {
        1.0
    };
    t.extend(w)
}

/// Whether uv lies outside a texture that does not repeat on that axis.
fn leaves(t: &Texture2D, uv: Vec2) -> bool {
    let w = t.wrap();
    let out = |c: f32, m: WrapMode| {
        !(0.0..=1.0).contains(&c) && matches!(m, WrapMode::Clamp | WrapMode::Border)
    };
    out(uv.x, w.u) || out(uv.y, w.v)
}

impl Shadow {
    /// How much of a light in world direction `dir` (towards it) arrives.
    pub(crate) fn visibility(
        &self,
        dir: Vec3,
        textures: &[Texture2D],
        horizons: &[HorizonMap],
        d: &Detail,
    ) -> f32 {
        match *self {
            Shadow::None => 1.0,
            Shadow::Horizon { map, at, frame } => {
                horizons[map].visibility(at, frame.to_texture(dir))
            }
            Shadow::Relief {
                hit,
                frame,
                height,
                dx,
                dy,
            } => {
                let h = Heights {
                    texture: &textures[height],
                    dx,
                    dy,
                };
                relief::lit(
                    &h,
                    hit,
                    frame.to_texture(dir),
                    d.height_scale,
                    d.linear_steps,
                )
            }
        }
    }
}
