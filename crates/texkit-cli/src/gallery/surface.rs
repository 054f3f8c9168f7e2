//! Figures of the seed's sections 2.4 to 2.7 (bump, horizon, parallax and
//! relief mapping), from the scenes `fig12_bump_sphere`,
//! `fig13_horizon_cylinders` and `fig15_relief_wall`, and two diagrams drawn
//! from the library's own computations.

use texkit::glam::{Vec2, Vec3};
use texkit::surface::height::Heights;
use texkit::surface::{relief, DetailKind, Frame};
use texkit::texture::WrapMode;
use texkit::{render, Aov, Filter, Image, Rgba, Scene, Texture2D};

use super::{draw_dot, draw_line, row, Figure};

const FIG12: &str = include_str!("../../../../scenes/fig12_bump_sphere.toml");
const FIG13: &str = include_str!("../../../../scenes/fig13_horizon_cylinders.toml");
const FIG15: &str = include_str!("../../../../scenes/fig15_relief_wall.toml");

pub const FIG11_BUMP_PRINCIPLE: Figure = Figure {
    number: 11,
    name: "bump_principle",
    section: "2.4",
    title: "Bump mapping: the principle",
    caption: "A cross-section. Left, the surface P(u) and its normals; middle, the bump \
              function B(u); right, the normals of P + B N, computed by texkit's bump mapping \
              from B's gradient and drawn on the flat surface: only the normals change, the \
              geometry does not.",
    render: bump_principle,
};

pub const FIG12_BUMP: Figure = Figure {
    number: 12,
    name: "bump_mapping",
    section: "2.4",
    title: "Bump mapping",
    caption: "Left, a sphere; right, the same sphere bump-mapped with a height field of bricks \
              (Blinn 1978). The shading shows the bricks' bevels and mortar, yet the silhouette \
              stays a smooth circle.",
    render: bump_mapping,
};

pub const FIG13_HORIZON: Figure = Figure {
    number: 13,
    name: "horizon_mapping",
    section: "2.5",
    title: "Horizon mapping: two cylinders at a grazing light",
    caption: "Left, bump mapping only: the bricks shade but cast no shadows. Right, horizon \
              mapping (Max 1988): each texel stores the horizon's elevation in 8 directions, and \
              a point is lit only where the light is above the horizon in its direction, so the \
              bricks shadow the mortar (seed Figures 13 and 14).",
    render: horizon_mapping,
};

pub const FIG14_HORIZON_MAP: Figure = Figure {
    number: 14,
    name: "horizon_map",
    section: "2.5",
    title: "The horizon map",
    caption: "The eight horizon angles of the bricks height field (k = 0.02), one tile an \
              azimuth from +u (0 degrees) anticlockwise in 45-degree steps, white = 90 degrees: \
              each tile is bright on the side of the bricks' edges that faces its direction.",
    render: horizon_map,
};

pub const FIG15_PARALLAX: Figure = Figure {
    number: 15,
    name: "parallax_mapping",
    section: "2.6",
    title: "Parallax mapping at increasing view angles",
    caption: "A brick wall seen 0, 35, 55 and 70 degrees from its normal. Top, bump mapping; \
              middle, parallax mapping (Kaneko et al. 2001), uv shifted by the depth times \
              V.xy / V.z; bottom, with Welsh's offset limiting (shift at most the depth), which \
              tames the swimming at grazing angles at the cost of depth.",
    render: parallax_mapping,
};

pub const FIG16_RELIEF_SEARCH: Figure = Figure {
    number: 16,
    name: "relief_search",
    section: "2.7",
    title: "Relief mapping: the ray search",
    caption: "A cross-section of the depth map (grey, depth down) and a view ray (black) \
              entering at the left. texkit's relief search, here with 8 linear steps (blue \
              dots; 16 by default) until one lies below the surface, then 5 binary steps (red; \
              6 by default) between it and the step before; the green dot is the hit it returns.",
    render: relief_search,
};

pub const FIG17_RELIEF_SHADOW: Figure = Figure {
    number: 17,
    name: "relief_self_shadowing",
    section: "2.7",
    title: "Relief mapping with self-shadowing",
    caption: "A relief-mapped brick wall on a single quad. Left, without self-shadowing; right, \
              with it: from each hit a second search towards the light finds whether the relief \
              blocks it. The quad's edge shows the bricks' silhouette: rays leaving the texture \
              are discarded.",
    render: relief_shadows,
};

pub const FIG17_COMPARISON: Figure = Figure {
    number: 17,
    name: "surface_detail_comparison",
    section: "2.4-2.7",
    title: "Surface-detail techniques against displaced geometry",
    caption: "One brick height field, from left: bump, parallax, parallax occlusion (16 layers), \
              relief (16 + 6 steps, self-shadowed), and the ground truth: the height field as \
              real geometry, one vertex a texel, with shadow rays. `texkit compare --details` \
              measures the differences (docs/PERFORMANCE.md).",
    render: comparison,
};

fn scene(text: &str) -> texkit::Result<Scene> {
    super::loaded(text)
}

fn one(s: &Scene) -> texkit::Result<Image<Rgba>> {
    render(s, Aov::Color, &|_, _| {})
}

/// `s` with every material's detail set to `kind`.
fn with_detail(mut s: Scene, kind: DetailKind) -> Scene {
    for m in &mut s.materials {
        m.detail.kind = kind;
    }
    s
}

fn bump_mapping() -> texkit::Result<Image<Rgba>> {
    let s = scene(FIG12)?;
    row(&[one(&with_detail(s.clone(), DetailKind::None))?, one(&s)?])
}

fn horizon_mapping() -> texkit::Result<Image<Rgba>> {
    let bump = scene(FIG13)?;
    let mut horizon = bump.clone();
    horizon.objects[0].material = 1;
    row(&[one(&bump)?, one(&horizon)?])
}

fn horizon_map() -> texkit::Result<Image<Rgba>> {
    let s = scene(FIG13)?;
    let map = &s.horizon_maps[0];
    let tiles: Vec<Image<Rgba>> = (0..8)
        .map(|k| {
            let img = map.textures()[k / 4].mipmap().level(0);
            // Angles are stored over pi / 2; show them brighter.
            img.map(|c| {
                let a = c.to_vec4()[k % 4].sqrt();
                Rgba::new(a, a, a, 1.0)
            })
        })
        .collect();
    let top = row(&tiles[..4])?;
    let bottom = row(&tiles[4..])?;
    Image::from_fn(top.width(), top.height() + bottom.height(), |x, y| {
        if y < top.height() {
            top.get(x, y)
        } else {
            bottom.get(x, y - top.height())
        }
    })
}

fn parallax_mapping() -> texkit::Result<Image<Rgba>> {
    let base = scene(FIG15)?;
    let mut rows = Vec::new();
    for (kind, limit) in [
        (DetailKind::Bump, false),
        (DetailKind::Parallax, false),
        (DetailKind::Parallax, true),
    ] {
        let mut panels = Vec::new();
        for degrees in [0f32, 35.0, 55.0, 70.0] {
            let mut s = with_detail(base.clone(), kind);
            s.output.width = 150;
            s.output.height = 150;
            s.output.shadows = false;
            s.materials[0].detail.offset_limiting = limit;
            let a = degrees.to_radians();
            s.camera.position = Vec3::new(a.sin(), 0.15, a.cos()) * 2.2;
            s.camera.look_at = Vec3::ZERO;
            s.camera.fov_y = 40.0;
            panels.push(one(&s)?);
        }
        rows.push(row(&panels)?);
    }
    let (w, h) = (rows[0].width(), rows[0].height());
    Image::from_fn(w, h * 3, |x, y| rows[(y / h) as usize].get(x, y % h))
}

fn relief_search() -> texkit::Result<Image<Rgba>> {
    // A profile that varies along u only: two bumps.
    let profile = |u: f32| {
        let b = |c: f32, w: f32| (1.0 - ((u - c) / w).powi(2)).max(0.0);
        (0.15 + 0.85 * b(0.35, 0.18).max(0.7 * b(0.68, 0.12))).min(1.0)
    };
    let img = Image::from_fn(512, 4, |x, _| {
        let h = profile((x as f32 + 0.5) / 512.0);
        Rgba::new(h, h, h, 1.0)
    })?;
    let tex = Texture2D::from_image(img)?
        .with_wrap(WrapMode::Clamp)
        .with_filter(Filter::Bilinear);
    let h = Heights {
        texture: &tex,
        dx: Vec2::ZERO,
        dy: Vec2::ZERO,
    };
    let k = 0.25;
    let (uv0, view) = (Vec2::new(0.1, 0.5), Vec3::new(-0.55, 0.0, 0.5));
    let mut probes = Vec::new();
    let hit = relief::search(&h, uv0, view, k, 8, 5, Some(&mut probes));
    let slope = -view.x / view.z;
    let (w, hgt) = (640u32, 280u32);
    let mut out = Image::new(w, hgt, Rgba::WHITE)?;
    let top = 30.0;
    let sx = w as f32;
    let sy = (hgt as f32 - 2.0 * top) / k;
    let to_px = |u: f32, depth: f32| Vec2::new(u * sx, top + depth * sy);
    // The solid below the depth map, in grey.
    for x in 0..w {
        let d = k * (1.0 - profile((x as f32 + 0.5) / w as f32));
        let y0 = to_px(0.0, d).y as u32;
        for y in y0.min(hgt)..hgt {
            out.set(x, y, Rgba::new(0.75, 0.75, 0.75, 1.0));
        }
    }
    let black = Rgba::new(0.0, 0.0, 0.0, 1.0);
    draw_line(
        &mut out,
        to_px(0.0, 0.0),
        to_px(1.0, 0.0),
        Rgba::new(0.4, 0.4, 0.4, 1.0),
    );
    let end = (1.0 - uv0.x) / slope;
    draw_line(
        &mut out,
        to_px(uv0.x, 0.0),
        to_px(uv0.x + slope * end.min(k), end.min(k)),
        black,
    );
    for p in &probes {
        let c = if p.binary {
            Rgba::new(0.85, 0.1, 0.1, 1.0)
        } else {
            Rgba::new(0.1, 0.3, 0.9, 1.0)
        };
        draw_dot(
            &mut out,
            to_px(uv0.x + slope * p.depth, p.depth),
            if p.binary { 3 } else { 4 },
            c,
        );
    }
    draw_dot(
        &mut out,
        to_px(hit.uv.x, hit.depth),
        4,
        Rgba::new(0.1, 0.7, 0.2, 1.0),
    );
    Ok(out)
}

fn relief_shadows() -> texkit::Result<Image<Rgba>> {
    let lit = scene(FIG15)?;
    let mut flat = lit.clone();
    flat.materials[0].detail.self_shadow = false;
    row(&[one(&flat)?, one(&lit)?])
}

fn comparison() -> texkit::Result<Image<Rgba>> {
    let base = scene(FIG15)?;
    let panels = [
        DetailKind::Bump,
        DetailKind::Parallax,
        DetailKind::Pom,
        DetailKind::Relief,
        DetailKind::Displace,
    ]
    .into_iter()
    .map(|k| {
        let mut s = with_detail(base.clone(), k);
        s.output.width = 180;
        s.output.height = 180;
        one(&s)
    })
    .collect::<texkit::Result<Vec<_>>>()?;
    row(&panels)
}

fn bump_principle() -> texkit::Result<Image<Rgba>> {
    let (w, h) = (300u32, 200u32);
    let bump = |u: f32| 0.5 - 0.5 * (u * std::f32::consts::TAU).cos();
    // B as a height texture along u, read through the library's bump normal.
    let img = Image::from_fn(1024, 2, |x, _| {
        let b = bump((x as f32 + 0.5) / 1024.0);
        Rgba::new(b, b, b, 1.0)
    })?;
    let tex = Texture2D::from_image(img)?
        .with_wrap(WrapMode::Clamp)
        .with_filter(Filter::Bilinear);
    let heights = Heights {
        texture: &tex,
        dx: Vec2::ZERO,
        dy: Vec2::ZERO,
    };
    // The surface: x = u, normal up; the frame of p(u, v) = (u, 0, v).
    let frame = Frame::from_tangents(Vec3::X, Vec3::Z, Vec3::Y).expect("a valid frame");
    let base_y = 150.0;
    // B is drawn 50 pixels high over the 260-pixel surface: that depth.
    let k = 50.0 / (w as f32 - 40.0);
    let px = |u: f32| 20.0 + u * (w as f32 - 40.0);
    let grey = Rgba::new(0.4, 0.4, 0.4, 1.0);
    let blue = Rgba::new(0.1, 0.3, 0.9, 1.0);
    let red = Rgba::new(0.85, 0.15, 0.1, 1.0);
    let mut panels = Vec::new();
    for panel in 0..3 {
        let mut out = Image::new(w, h, Rgba::WHITE)?;
        match panel {
            1 => {
                for i in 0..200 {
                    let (a, b) = (i as f32 / 200.0, (i + 1) as f32 / 200.0);
                    let y = |u: f32| base_y - bump(u) * 50.0;
                    draw_line(
                        &mut out,
                        Vec2::new(px(a), y(a)),
                        Vec2::new(px(b), y(b)),
                        red,
                    );
                }
                draw_line(
                    &mut out,
                    Vec2::new(px(0.0), base_y),
                    Vec2::new(px(1.0), base_y),
                    grey,
                );
            }
            _ => {
                draw_line(
                    &mut out,
                    Vec2::new(px(0.0), base_y),
                    Vec2::new(px(1.0), base_y),
                    Rgba::new(0.0, 0.0, 0.0, 1.0),
                );
                for i in 0..=20 {
                    let u = i as f32 / 20.0;
                    let n = if panel == 0 {
                        Vec3::Y
                    } else {
                        texkit::surface::bump::bumped(
                            &frame,
                            k,
                            texkit::surface::bump::gradient(&heights, Vec2::new(u, 0.5)),
                        )
                    };
                    let tip = Vec2::new(px(u) + n.x * 60.0, base_y - n.y * 60.0);
                    draw_line(&mut out, Vec2::new(px(u), base_y), tip, blue);
                    draw_dot(&mut out, tip, 1, blue);
                }
            }
        }
        panels.push(out);
    }
    row(&panels)
}
