//! Figures of the seed's section 4 (texture anti-aliasing).

use texkit::glam::Vec2;
use texkit::procedural::pattern::test_card;
use texkit::render::probe;
use texkit::texture::{Footprint, SummedAreaTable};
use texkit::{
    render, Aov, Filter, FilterOptions, Image, MipFilter, MipMap, Rgba, Scene, TexCoord, Texture2D,
    Wrap2, WrapMode,
};

use super::{column, draw_dot, draw_ellipse, draw_line, draw_polygon, magnify, paste, row, Figure};

const GAP: u32 = 4;
const PAPER: Rgba = Rgba::new(1.0, 1.0, 1.0, 1.0);

pub const FIG20_FOOTPRINT: Figure = Figure {
    number: 20,
    name: "pixel_footprint",
    section: "4",
    title: "The footprint of a pixel in texture space",
    caption: "Left, a coarse 32 x 24 render of a plane at a grazing angle (magnified), four \
              pixels marked; right, the texture (one period, the panel tiled twice), with the \
              footprint of each marked pixel in its colour: the parallelogram spanned by the \
              exact derivatives (du/dx, dv/dx) and (du/dy, dv/dy). Farther pixels cover more \
              texels and longer, thinner shapes; a weighted average over the footprint is \
              what every filter approximates.",
    render: footprint,
};

pub const FIG21_CONVOLUTION: Figure = Figure {
    number: 21,
    name: "direct_convolution",
    section: "4.1",
    title: "Direct convolution: simple shapes approximate the covered area",
    caption: "Left, the footprints of Figure 20 approximated by the two shapes of the \
              convolve filter: the parallelogram (black) and its inscribed ellipse (colour). \
              Right, the plane rendered at 128 x 124 with convolve over the \
              parallelogram (top) and over the ellipse (bottom): the exact average of the \
              bilinear texture over each shape on level 0.",
    render: convolution,
};

pub const FIG24_DIAGONALS: Figure = Figure {
    number: 24,
    name: "lod_diagonals",
    section: "4.2",
    title: "Mip-mapping texture level derivation by length of diagonals",
    caption: "One pixel's footprint (black) with its projected diagonals d1 = dx + dy and \
              d2 = dx - dy (red, blue). The seed's rule D = log2(max(|d1|, |d2|)) reads the \
              level whose texels are as wide as the longer diagonal (red square); OpenGL's \
              axis rule D = log2(max(|dx|, |dy|)) reads a finer one (green square).",
    render: diagonals,
};

pub const FIG24_QUAD_DERIVATIVES: Figure = Figure {
    number: 24,
    name: "quad_derivatives",
    section: "4.2",
    title: "One level of detail a 2 x 2 quad, as GPUs take it",
    caption: "A plane to the horizon, trilinear. Left, each pixel's exact derivatives; \
              middle, `derivatives = \"quad\"`: every pixel of a 2 x 2 quad takes the forward \
              differences of uv at the quad's top-left pixel (GL's dFdxCoarse), so the quad \
              shares one footprint and one level; right, their difference x 16. Below, a \
              32 x 20 window of the level of detail D (the uv AOV, magnified 8x, stretched \
              to the window's range): exact, quad (constant on each 2 x 2 block) and their \
              difference |D_quad - D_exact|, stretched to its own range (at most a few \
              hundredths of a level).",
    render: quad_derivatives,
};

fn quad_derivatives() -> texkit::Result<Image<Rgba>> {
    let text = "[output]\nwidth = 256\nheight = 160\n\n\
                [camera]\nposition = [0, 1, 0]\nlook_at = [0.5, 0.75, -1]\nfov_y = 50\n\n\
                [[textures]]\nname = \"card\"\npattern = \"test_card\"\nsize = 256\nfilter = \"trilinear\"\n\n\
                [[materials]]\nname = \"ground\"\nbase_color = \"card\"\nlighting = \"unlit\"\n\n\
                [[objects]]\ntype = \"quad\"\nmaterial = \"ground\"\n\
                positions = [[-400, 0, -0.5], [400, 0, -0.5], [400, 0, -400], [-400, 0, -400]]\n\
                uvs = [[-100, 0], [100, 0], [100, 100], [-100, 100]]\n";
    let mut scene = super::loaded(text)?;
    let exact = render(&scene, Aov::Color, &|_, _| {})?;
    let exact_d = render(&scene, Aov::Uv, &|_, _| {})?;
    scene.output.derivatives = texkit::Derivatives::Quad;
    let quad = render(&scene, Aov::Color, &|_, _| {})?;
    let quad_d = render(&scene, Aov::Uv, &|_, _| {})?;
    let diff = Image::from_fn(exact.width(), exact.height(), |x, y| {
        let d = ((exact.get(x, y).to_vec4() - quad.get(x, y).to_vec4()).abs() * 16.0)
            .min(texkit::glam::Vec4::ONE);
        Rgba::new(d.x, d.y, d.z, 1.0)
    })?;
    // D in a 32 x 20 window below the horizon, stretched to its range,
    // and the quad's D minus the exact D, stretched likewise.
    let (x0, y0) = (112, 80);
    let at = |d: &Image<Rgba>, x: u32, y: u32| d.get(x0 + x, y0 + y).b;
    let range = |f: &dyn Fn(u32, u32) -> f32| {
        let v: Vec<f32> = (0..20)
            .flat_map(|y| (0..32).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect();
        let lo = v.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        (lo, (hi - lo).max(1e-6))
    };
    let grey = |f: &dyn Fn(u32, u32) -> f32, (lo, span): (f32, f32)| {
        Image::from_fn(32, 20, |x, y| {
            let v = ((f(x, y) - lo) / span).clamp(0.0, 1.0);
            Rgba::new(v, v, v, 1.0)
        })
        .and_then(|w| magnify(&w, 8))
    };
    let (de, dq) = (|x, y| at(&exact_d, x, y), |x, y| at(&quad_d, x, y));
    let dd = |x, y| (at(&quad_d, x, y) - at(&exact_d, x, y)).abs();
    let levels = range(&de);
    column(&[
        row(&[exact, quad, diff])?,
        row(&[
            grey(&de, levels)?,
            grey(&dq, levels)?,
            grey(&dd, range(&dd))?,
        ])?,
    ])
}

pub const FIG26_SAT: Figure = Figure {
    number: 26,
    name: "sat_generation",
    section: "4.3",
    title: "Summed area table generation",
    caption: "Left, a 16 x 16 texture (magnified); middle, its summed-area table S(u0, v0), the \
              sum of all texels in the rectangle (0, 0) - (u0, v0), shown as S / S(W, H); the \
              outlined rectangle is the region summed into the marked entry. The table is \
              accumulated in f64 after subtracting the mean, so sums stay exact enough for \
              8192 x 8192 textures.",
    render: sat_generation,
};

pub const FIG27_SAT_ACCESS: Figure = Figure {
    number: 27,
    name: "sat_access",
    section: "4.3",
    title: "Summed area table access",
    caption: "The sum over a box from four reads: S(x1, y1) (red) - S(x0, y1) (green) - \
              S(x1, y0) (blue) + S(x0, y0) (yellow). Right, two swatches: the box mean from \
              the four reads and the brute-force mean of its texels, equal.",
    render: sat_access,
};

pub const FIG22_PYRAMID: Figure = Figure {
    number: 22,
    name: "mip_pyramid",
    section: "4.2",
    title: "Mip-mapping texture downsampling",
    caption: "A 256 x 256 texture and its box-filtered levels, each half the size of the one \
              before, down to a single texel, shown at their true sizes.",
    render: pyramid,
};

pub const FIG23_STORAGE: Figure = Figure {
    number: 23,
    name: "mip_storage",
    section: "4.2",
    title: "Mip-mapping texture storage scheme",
    caption: "Williams' layout: the red, green and blue channels of each level in three \
              quadrants, the next level recursively in the fourth. The image is 2W x 2H: \
              one third more memory than the texture.",
    render: storage,
};

pub const FIG25_UPSAMPLING: Figure = Figure {
    number: 25,
    name: "upsampling",
    section: "4.2",
    title: "Mip-mapping texture enlargement interpolation",
    caption: "An 8 x 8 texture magnified 32 times (mip level D = -5): left, the nearest texel; \
              right, the trilinear filter, which at D < 0 interpolates the finest level \
              bilinearly as the seed's formula says.",
    render: upsampling,
};

fn pyramid_of_test_card() -> texkit::Result<MipMap> {
    MipMap::from_image(test_card(256)?, MipFilter::Box, Wrap2::default())
}

fn pyramid() -> texkit::Result<Image<Rgba>> {
    let mip = pyramid_of_test_card()?;
    let width: u32 = (0..mip.level_count())
        .map(|k| mip.level_size(k).0 + GAP)
        .sum();
    let mut out = Image::new(width + GAP, 256 + 2 * GAP, PAPER)?;
    let mut x = GAP;
    for k in 0..mip.level_count() {
        let level = mip.level(k);
        paste(&mut out, &level, x, GAP);
        x += level.width() + GAP;
    }
    Ok(out)
}

fn storage() -> texkit::Result<Image<Rgba>> {
    pyramid_of_test_card()?.packed_storage()
}

fn upsampling() -> texkit::Result<Image<Rgba>> {
    let small = Image::from_fn(8, 8, |x, y| {
        let h = (x * 7 + y * 13) % 8;
        Rgba::new(
            0.1 + 0.8 * f32::from(h & 1 == 1),
            0.1 + 0.1 * h as f32,
            0.1 + 0.8 * f32::from(h & 4 == 4),
            1.0,
        )
    })?;
    let tex = Texture2D::from_image(small)?.with_wrap(WrapMode::Clamp);
    const SIZE: u32 = 256;
    let mut out = Image::new(2 * SIZE + 3 * GAP, SIZE + 2 * GAP, PAPER)?;
    for (n, filter) in [Filter::Nearest, Filter::Trilinear].into_iter().enumerate() {
        let t = tex.clone().with_filter(filter);
        let step = 1.0 / SIZE as f32;
        let coords: Vec<TexCoord> = (0..SIZE * SIZE)
            .map(|i| {
                let (x, y) = (i % SIZE, i / SIZE);
                TexCoord::new(
                    Vec2::new((x as f32 + 0.5) * step, (y as f32 + 0.5) * step),
                    Vec2::new(step, 0.0),
                    Vec2::new(0.0, step),
                )
            })
            .collect();
        let mut texels = vec![Rgba::TRANSPARENT; coords.len()];
        t.sample_many(&coords, &mut texels)?;
        let panel = Image::from_vec(SIZE, SIZE, texels)?;
        paste(&mut out, &panel, GAP + n as u32 * (SIZE + GAP), GAP);
    }
    Ok(out)
}

const FIG20: &str = include_str!("../../../../scenes/fig20_footprint.toml");

/// The marked pixels of Figures 20, 21 and 24, far to near, and their colours.
const MARKED: [((u32, u32), Rgba); 4] = [
    ((16, 6), Rgba::new(0.9, 0.1, 0.1, 1.0)),
    ((9, 10), Rgba::new(0.1, 0.6, 0.1, 1.0)),
    ((22, 15), Rgba::new(0.1, 0.3, 0.9, 1.0)),
    ((14, 21), Rgba::new(0.8, 0.1, 0.8, 1.0)),
];

/// Texture-panel scale: one texture period is this many panel pixels.
const PERIOD: f32 = 256.0;

fn footprint_scene() -> texkit::Result<Scene> {
    super::loaded(FIG20)
}

/// The marked pixels' lookups: uv and exact derivatives.
fn marked_lookups(s: &Scene) -> texkit::Result<Vec<TexCoord>> {
    let pixels: Vec<(u32, u32)> = MARKED.iter().map(|m| m.0).collect();
    probe(s, &pixels)?
        .into_iter()
        .map(|c| {
            c.ok_or_else(|| texkit::Error::Io {
                path: "scenes/fig20_footprint.toml".into(),
                source: std::io::Error::other("a marked pixel misses the plane"),
            })
        })
        .collect()
}

/// The texture tiled 2 x 2, and where a lookup's centre falls on it (the
/// centre moved by whole periods into the middle of the panel).
fn tiled_texture() -> texkit::Result<Image<Rgba>> {
    let card = test_card(256)?;
    // Lightened, so the drawn footprints stand out.
    Image::from_fn(512, 512, |x, y| {
        let c = card.get(x % 256, y % 256).to_vec4() * 0.3 + 0.7;
        Rgba::new(c.x, c.y, c.z, 1.0)
    })
}

/// Offsets that draw a line three pixels wide.
const THICK: [Vec2; 3] = [Vec2::ZERO, Vec2::X, Vec2::Y];

fn panel_centre(c: &TexCoord) -> Vec2 {
    (c.uv - c.uv.floor()) * PERIOD + Vec2::splat(PERIOD / 2.0)
}

/// The four corners of a lookup's footprint parallelogram on the panel.
fn parallelogram(c: &TexCoord) -> [Vec2; 4] {
    let (o, dx, dy) = (panel_centre(c), c.dx * PERIOD * 0.5, c.dy * PERIOD * 0.5);
    [o - dx - dy, o + dx - dy, o + dx + dy, o - dx + dy]
}

/// The coarse render, magnified 8 x, with the marked pixels outlined.
fn marked_render(s: &Scene) -> texkit::Result<Image<Rgba>> {
    let mut img = magnify(&render(s, Aov::Color, &|_, _| {})?, 8)?;
    for &((i, j), colour) in &MARKED {
        let (x, y) = (i as f32 * 8.0, j as f32 * 8.0);
        for inset in [0.0, 1.0] {
            draw_polygon(
                &mut img,
                &[
                    Vec2::new(x + inset, y + inset),
                    Vec2::new(x + 7.0 - inset, y + inset),
                    Vec2::new(x + 7.0 - inset, y + 7.0 - inset),
                    Vec2::new(x + inset, y + 7.0 - inset),
                ],
                colour,
            );
        }
    }
    Ok(img)
}

fn footprint() -> texkit::Result<Image<Rgba>> {
    let s = footprint_scene()?;
    let mut tex = tiled_texture()?;
    for (c, &(_, colour)) in marked_lookups(&s)?.iter().zip(&MARKED) {
        let corners = parallelogram(c);
        for d in THICK {
            draw_polygon(&mut tex, &corners.map(|p| p + d), colour);
        }
        draw_dot(&mut tex, panel_centre(c), 2, colour);
    }
    row(&[marked_render(&s)?, tex])
}

fn convolution() -> texkit::Result<Image<Rgba>> {
    let s = footprint_scene()?;
    let mut tex = tiled_texture()?;
    for (c, &(_, colour)) in marked_lookups(&s)?.iter().zip(&MARKED) {
        draw_polygon(&mut tex, &parallelogram(c), Rgba::BLACK);
        // The image of the pixel's inscribed disc: centre + (dx cos t + dy sin t) / 2.
        let (o, dx, dy) = (panel_centre(c), c.dx * PERIOD * 0.5, c.dy * PERIOD * 0.5);
        for d in THICK {
            draw_ellipse(&mut tex, o + d, dx, dy, colour);
        }
    }
    // Two renders, one above the other, as tall together as the texture
    // panel beside them.
    let mut big = s.clone();
    big.output.width = 128;
    big.output.height = 124;
    let shape = |f: Footprint| {
        let o = FilterOptions::new(Filter::Convolve).with_footprint(f);
        render(
            &texkit::compare::with_filter(&big, o),
            Aov::Color,
            &|_, _| {},
        )
    };
    row(&[
        tex,
        column(&[
            magnify(&shape(Footprint::Parallelogram)?, 2)?,
            magnify(&shape(Footprint::Ellipse)?, 2)?,
        ])?,
    ])
}

fn diagonals() -> texkit::Result<Image<Rgba>> {
    let s = footprint_scene()?;
    let c = marked_lookups(&s)?[1];
    // Zoomed so the footprint's longer diagonal spans 300 of the 512 pixels.
    let (dx, dy) = (c.dx * PERIOD, c.dy * PERIOD);
    let diagonal = (dx + dy).length().max((dx - dy).length());
    let axis = dx.length().max(dy.length());
    let zoom = 300.0 / diagonal;
    let card = test_card(256)?;
    let centre = (c.uv - c.uv.floor()) * PERIOD;
    let mut tex = Image::from_fn(512, 512, |x, y| {
        let t = centre + (Vec2::new(x as f32, y as f32) - 256.0) / zoom;
        let k = card.get(
            t.x.rem_euclid(256.0) as u32 % 256,
            t.y.rem_euclid(256.0) as u32 % 256,
        );
        let v = k.to_vec4() * 0.3 + 0.7;
        Rgba::new(v.x, v.y, v.z, 1.0)
    })?;
    let o = Vec2::splat(256.0);
    let (dx, dy) = (dx * zoom, dy * zoom);
    let red = Rgba::new(0.9, 0.1, 0.1, 1.0);
    let blue = Rgba::new(0.1, 0.3, 0.9, 1.0);
    let green = Rgba::new(0.1, 0.6, 0.1, 1.0);
    let corners = [
        o - (dx + dy) * 0.5,
        o + (dx - dy) * 0.5,
        o + (dx + dy) * 0.5,
        o - (dx - dy) * 0.5,
    ];
    // The level's texel: a square of side 2^D around the centre.
    let square = |side: f32| {
        let h = side * zoom * 0.5;
        [
            o + Vec2::new(-h, -h),
            o + Vec2::new(h, -h),
            o + Vec2::new(h, h),
            o + Vec2::new(-h, h),
        ]
    };
    for d in THICK {
        draw_polygon(&mut tex, &corners.map(|p| p + d), Rgba::BLACK);
        draw_line(&mut tex, corners[0] + d, corners[2] + d, red);
        draw_line(&mut tex, corners[1] + d, corners[3] + d, blue);
        draw_polygon(&mut tex, &square(diagonal).map(|p| p + d), red);
        draw_polygon(&mut tex, &square(axis).map(|p| p + d), green);
    }
    Ok(tex)
}

/// A 16 x 16 texture of coloured blocks, for the summed-area figures.
fn blocks() -> texkit::Result<Image<Rgba>> {
    Image::from_fn(16, 16, |x, y| {
        let h = (x / 2 * 5 + y / 2 * 3) % 7;
        Rgba::new(
            0.15 + 0.7 * f32::from(h & 1 == 1),
            0.15 + 0.1 * h as f32,
            0.15 + 0.7 * f32::from(h & 4 == 4),
            1.0,
        )
    })
}

const CELL: u32 = 16;

fn sat_generation() -> texkit::Result<Image<Rgba>> {
    let img = blocks()?;
    let sat = SummedAreaTable::new(&img)?;
    let total = sat.box_mean(0.0, 0.0, 16.0, 16.0, Wrap2::default(), Rgba::TRANSPARENT);
    // Entry (x, y) is the sum over [0, x + 1] x [0, y + 1].
    let table = Image::from_fn(16, 16, |x, y| {
        let (x1, y1) = (f64::from(x + 1), f64::from(y + 1));
        let m = sat.box_mean(0.0, 0.0, x1, y1, Wrap2::default(), Rgba::TRANSPARENT);
        let k = (x1 * y1 / 256.0) as f32;
        let l = |a: f32, t: f32| a * k / t;
        Rgba::new(l(m.r, total.r), l(m.g, total.g), l(m.b, total.b), 1.0)
    })?;
    let mut tex = magnify(&img, CELL)?;
    let mut tab = magnify(&table, CELL)?;
    let (u0, v0) = (10.0, 6.0);
    let black = Rgba::BLACK;
    let c = CELL as f32;
    for d in [0.0, 1.0] {
        draw_polygon(
            &mut tex,
            &[
                Vec2::new(d, d),
                Vec2::new(u0 * c - d, d),
                Vec2::new(u0 * c - d, v0 * c - d),
                Vec2::new(d, v0 * c - d),
            ],
            black,
        );
    }
    draw_dot(
        &mut tab,
        Vec2::new((u0 - 0.5) * c, (v0 - 0.5) * c),
        3,
        Rgba::new(0.9, 0.1, 0.1, 1.0),
    );
    row(&[tex, tab])
}

fn sat_access() -> texkit::Result<Image<Rgba>> {
    let img = blocks()?;
    let sat = SummedAreaTable::new(&img)?;
    let (x0, y0, x1, y1) = (3u32, 4u32, 12u32, 13u32);
    let mut tex = magnify(&img, CELL)?;
    let c = CELL as f32;
    let (a, b) = (
        Vec2::new(x0 as f32, y0 as f32) * c,
        Vec2::new(x1 as f32, y1 as f32) * c,
    );
    for d in [Vec2::ZERO, Vec2::ONE] {
        draw_polygon(
            &mut tex,
            &[
                a + d,
                Vec2::new(b.x, a.y) + d,
                b + d,
                Vec2::new(a.x, b.y) + d,
            ],
            Rgba::BLACK,
        );
    }
    for (p, colour) in [
        (b, Rgba::new(0.9, 0.1, 0.1, 1.0)),
        (Vec2::new(a.x, b.y), Rgba::new(0.1, 0.7, 0.1, 1.0)),
        (Vec2::new(b.x, a.y), Rgba::new(0.1, 0.3, 0.9, 1.0)),
        (a, Rgba::new(0.95, 0.85, 0.1, 1.0)),
    ] {
        draw_dot(&mut tex, p, 4, Rgba::BLACK);
        draw_dot(&mut tex, p, 3, colour);
    }
    let fast = sat.box_mean(
        x0.into(),
        y0.into(),
        x1.into(),
        y1.into(),
        Wrap2::default(),
        Rgba::TRANSPARENT,
    );
    let mut sum = texkit::glam::Vec4::ZERO;
    for y in y0..y1 {
        for x in x0..x1 {
            sum += img.get(x, y).to_vec4();
        }
    }
    let brute: Rgba = (sum / ((x1 - x0) * (y1 - y0)) as f32).into();
    let swatch = |c: Rgba| Image::new(96, 96, c);
    row(&[tex, swatch(fast)?, swatch(brute)?])
}

pub const FIG22_UDIM_SEAMS: Figure = Figure {
    number: 22,
    name: "udim_seams",
    section: "4.2",
    title: "Mip-mapping across the tiles of a UDIM set",
    caption: "A plane textured by a UDIM set of 4 x 2 tiled files (1001 to 1014, each 256 x 256, \
              a distinct colour under a fine checker), read through the tile cache with the \
              trilinear filter. Left, texkit: the set is one mosaic, so footprints that cross a \
              tile edge average the texels on both sides. Middle, each tile filtered alone and \
              clamped at its edges, as OpenImageIO's TextureSystem does: hard, aliased steps \
              along every seam. Right, their difference (x 4): on the seams, and at the set's outer \
              edge, where the set (whose uv outside its tiles reads the border colour) fades \
              to that colour.",
    render: udim_seams,
};

/// Tile (u, v) of the figure's UDIM set: its colour under an 8-texel checker.
fn udim_tile(u: u32, v: u32) -> texkit::Result<Image<Rgba>> {
    let hue = (u + 4 * v) as f32 / 8.0;
    let base = Rgba::new(
        0.5 + 0.5 * (std::f32::consts::TAU * hue).cos(),
        0.5 + 0.5 * (std::f32::consts::TAU * (hue + 0.33)).cos(),
        0.5 + 0.5 * (std::f32::consts::TAU * (hue + 0.67)).cos(),
        1.0,
    );
    Image::from_fn(256, 256, |x, y| {
        let k = if (x / 8 + y / 8) % 2 == 0 { 1.0 } else { 0.35 };
        Rgba::new(base.r * k, base.g * k, base.b * k, 1.0)
    })
}

fn udim_seams() -> texkit::Result<Image<Rgba>> {
    use texkit::texture::maketx::write_tiled;
    use texkit::texture::tiled::{SampleFormat, TiledOptions};
    let dir = std::env::temp_dir().join(format!("texkit-gallery-udim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|source| texkit::Error::Io {
        path: dir.clone(),
        source,
    })?;
    let clamp = Wrap2::both(WrapMode::Clamp);
    let options = TiledOptions {
        format: SampleFormat::Float,
        ..TiledOptions::default()
    };
    let camera = "[output]\nwidth = 384\nheight = 256\n\n[camera]\nposition = [0, 1.6, 1]\nlook_at = [0, 0, -5]\nfov_y = 55\n\n";
    let (mut set, mut alone) = (String::from(camera), String::from(camera));
    set += "[[textures]]\nname = \"set\"\nfile = \"tile.<UDIM>.exr\"\nfilter = \"trilinear\"\n\n\
            [[materials]]\nname = \"set\"\nbase_color = \"set\"\nlighting = \"unlit\"\n\n\
            [[objects]]\ntype = \"quad\"\nmaterial = \"set\"\n\
            positions = [[-4, 0, 0], [4, 0, 0], [4, 0, -8], [-4, 0, -8]]\n\
            uvs = [[0, 0], [4, 0], [4, 2], [0, 2]]\n\n";
    for v in 0..2 {
        for u in 0..4 {
            let mip = MipMap::from_image(udim_tile(u, v)?, MipFilter::Box, clamp)?;
            let name = format!("tile.{}.exr", 1001 + u + 10 * v);
            write_tiled(&dir.join(&name), &mip, clamp, MipFilter::Box, &options)?;
            let (x0, z0) = (-4.0 + 2.0 * u as f32, -4.0 * v as f32);
            alone += &format!(
                "[[textures]]\nname = \"t{u}{v}\"\nfile = \"{name}\"\nfilter = \"trilinear\"\nwrap = \"clamp\"\n\n\
                 [[materials]]\nname = \"t{u}{v}\"\nbase_color = \"t{u}{v}\"\nlighting = \"unlit\"\n\n\
                 [[objects]]\ntype = \"quad\"\nmaterial = \"t{u}{v}\"\n\
                 positions = [[{x0}, 0, {z0}], [{x1}, 0, {z0}], [{x1}, 0, {z1}], [{x0}, 0, {z1}]]\n\
                 uvs = [[0, 0], [1, 0], [1, 1], [0, 1]]\n\n",
                x1 = x0 + 2.0,
                z1 = z0 - 4.0,
            );
        }
    }
    let render_text = |text: &str| -> texkit::Result<Image<Rgba>> {
        let scene = Scene::from_toml(text, &dir)?;
        render(&scene, Aov::Color, &|_, _| {})
    };
    let (a, b) = (render_text(&set), render_text(&alone));
    let _ = std::fs::remove_dir_all(&dir);
    let (a, b) = (a?, b?);
    let diff = Image::from_fn(a.width(), a.height(), |x, y| {
        let d = ((a.get(x, y).to_vec4() - b.get(x, y).to_vec4()).abs() * 4.0)
            .min(texkit::glam::Vec4::ONE);
        Rgba::new(d.x, d.y, d.z, 1.0)
    })?;
    row(&[a, b, diff])
}
