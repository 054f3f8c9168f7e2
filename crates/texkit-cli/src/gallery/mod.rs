//! The gallery: each figure of the seed that texkit can reproduce, as a
//! function from built-in inputs to an image.

mod antialias;
mod environment;
mod mapping;
mod materials;
mod surface;

use texkit::glam::Vec2;
use texkit::{Image, Rgba};

/// One figure of the seed.
pub struct Figure {
    /// The seed's figure number.
    pub number: u32,
    /// Short name used in the file name.
    pub name: &'static str,
    /// The seed's section.
    pub section: &'static str,
    /// Title line.
    pub title: &'static str,
    /// What the image shows, for the caption.
    pub caption: &'static str,
    /// Makes the image.
    pub render: fn() -> texkit::Result<Image<Rgba>>,
}

impl Figure {
    /// `figNN_name.png`.
    pub fn file_name(&self) -> String {
        format!("fig{:02}_{}.png", self.number, self.name)
    }
}

/// Every figure, in the seed's order.
pub static FIGURES: &[Figure] = &[
    mapping::FIG01_GRADIENT,
    materials::FIG01_CHANNELS,
    materials::FIG01_TRANSPARENCY,
    mapping::FIG02_MAPPING,
    mapping::FIG05_TRIANGLE,
    mapping::FIG06_PATCH,
    mapping::FIG07_PYRAMID,
    mapping::FIG07_BAKED,
    mapping::FIG07_MARBLE_SPHERE,
    mapping::FIG07_NOISE,
    mapping::FIG08_BOMBING,
    mapping::FIG08_TEXTURE_BOMBING,
    environment::FIG09_REFLECTION,
    environment::FIG09_DIFFUSE,
    environment::FIG10_GENERATION,
    surface::FIG11_BUMP_PRINCIPLE,
    surface::FIG12_BUMP,
    surface::FIG13_HORIZON,
    surface::FIG14_HORIZON_MAP,
    surface::FIG15_PARALLAX,
    surface::FIG16_RELIEF_SEARCH,
    surface::FIG17_RELIEF_SHADOW,
    surface::FIG17_COMPARISON,
    mapping::FIG18_AFFINE,
    mapping::FIG19_POLE,
    mapping::FIG19_PROCEDURAL_PLANE,
    antialias::FIG20_FOOTPRINT,
    antialias::FIG21_CONVOLUTION,
    antialias::FIG22_PYRAMID,
    antialias::FIG22_UDIM_SEAMS,
    materials::FIG22_ALPHA_COVERAGE,
    antialias::FIG23_STORAGE,
    antialias::FIG24_DIAGONALS,
    antialias::FIG24_QUAD_DERIVATIVES,
    antialias::FIG25_UPSAMPLING,
    antialias::FIG26_SAT,
    antialias::FIG27_SAT_ACCESS,
];

/// The gallery page: every figure with its caption.
pub fn index_html(figures: &[&Figure]) -> String {
    let mut s = String::from(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n\
         <title>texkit gallery</title>\n<style>\
         body{font-family:system-ui,sans-serif;max-width:72rem;margin:2rem auto;padding:0 1rem;color:#222}\
         figure{margin:2rem 0}img{max-width:100%;image-rendering:pixelated;border:1px solid #ccc}\
         figcaption{margin-top:.5rem}.sec{color:#666}</style></head><body>\n\
         <h1>texkit gallery</h1>\n<p>The figures of the lecture notes <em>Texturing</em> \
         (Sikachev &amp; K&ouml;nig, 2011), reproduced by texkit from built-in inputs.</p>\n",
    );
    for f in figures {
        let file = f.file_name();
        // Several images can belong to one seed figure: the file's stem is
        // the unique id, and a companion's title already names its figure.
        let label = if f.title.starts_with("Companion to") {
            f.title.to_string()
        } else {
            format!("Figure {}: {}", f.number, f.title)
        };
        s.push_str(&format!(
            "<figure id=\"{id}\"><img src=\"{file}\" alt=\"{title}\">\
             <figcaption><strong>{label}.</strong> {caption} \
             <span class=\"sec\">(seed section {section})</span></figcaption></figure>\n",
            id = file.trim_end_matches(".png"),
            title = f.title,
            caption = f.caption,
            section = f.section,
        ));
    }
    s.push_str("</body></html>\n");
    s
}

/// Copies `src` into `dst` with its top left corner at (x, y), clipped.
pub fn paste(dst: &mut Image<Rgba>, src: &Image<Rgba>, x: u32, y: u32) {
    for j in 0..src.height() {
        for i in 0..src.width() {
            if x + i < dst.width() && y + j < dst.height() {
                dst.set(x + i, y + j, src.get(i, j));
            }
        }
    }
}

/// Images side by side on white, with gaps, aligned at the top.
pub fn row(panels: &[Image<Rgba>]) -> texkit::Result<Image<Rgba>> {
    const GAP: u32 = 4;
    let w: u32 = panels.iter().map(|p| p.width() + GAP).sum::<u32>() + GAP;
    let h = panels.iter().map(Image::height).max().unwrap_or(0) + 2 * GAP;
    let mut out = Image::new(w, h, Rgba::WHITE)?;
    let mut x = GAP;
    for p in panels {
        paste(&mut out, p, x, GAP);
        x += p.width() + GAP;
    }
    Ok(out)
}

/// Images one above the other on white, with gaps, aligned at the left.
pub fn column(panels: &[Image<Rgba>]) -> texkit::Result<Image<Rgba>> {
    const GAP: u32 = 4;
    let w = panels.iter().map(Image::width).max().unwrap_or(0) + 2 * GAP;
    let h: u32 = panels.iter().map(|p| p.height() + GAP).sum::<u32>() + GAP;
    let mut out = Image::new(w, h, Rgba::WHITE)?;
    let mut y = GAP;
    for p in panels {
        paste(&mut out, p, GAP, y);
        y += p.height() + GAP;
    }
    Ok(out)
}

/// A one-pixel line from a to b (pixel coordinates), clipped to the image.
pub fn draw_line(img: &mut Image<Rgba>, a: Vec2, b: Vec2, c: Rgba) {
    let steps = (b - a).abs().max_element().ceil().clamp(1.0, 1e5) as u32;
    for k in 0..=steps {
        let p = a + (b - a) * (k as f32 / steps as f32);
        let (x, y) = (p.x.floor(), p.y.floor());
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.set(x as u32, y as u32, c);
        }
    }
}

/// A closed polygon through `points`.
pub fn draw_polygon(img: &mut Image<Rgba>, points: &[Vec2], c: Rgba) {
    for (k, &a) in points.iter().enumerate() {
        draw_line(img, a, points[(k + 1) % points.len()], c);
    }
}

/// The ellipse centre + a cos t + b sin t.
pub fn draw_ellipse(img: &mut Image<Rgba>, centre: Vec2, a: Vec2, b: Vec2, c: Rgba) {
    let points: Vec<Vec2> = (0..96)
        .map(|k| {
            let t = k as f32 / 96.0 * std::f32::consts::TAU;
            centre + a * t.cos() + b * t.sin()
        })
        .collect();
    draw_polygon(img, &points, c);
}

/// A filled square of side 2 r + 1 around p.
pub fn draw_dot(img: &mut Image<Rgba>, p: Vec2, r: i32, c: Rgba) {
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (
                p.x.floor() as i64 + i64::from(dx),
                p.y.floor() as i64 + i64::from(dy),
            );
            if x >= 0 && y >= 0 && x < i64::from(img.width()) && y < i64::from(img.height()) {
                img.set(x as u32, y as u32, c);
            }
        }
    }
}

/// `img` magnified `k` times (nearest), so small textures read as texels.
pub fn magnify(img: &Image<Rgba>, k: u32) -> texkit::Result<Image<Rgba>> {
    Image::from_fn(img.width() * k, img.height() * k, |x, y| {
        img.get(x / k, y / k)
    })
}

/// A built-in scene file's text as a scene ready to render: parsed, with
/// the environment maps it makes from itself baked.
pub fn loaded(text: &str) -> texkit::Result<texkit::Scene> {
    let mut s = texkit::Scene::from_toml(text, std::path::Path::new("."))?;
    texkit::render::bake_environments(&mut s)?;
    Ok(s)
}
