//! The material properties of the seed's introduction (colour, reflection,
//! gloss, transparency, bump) each driven by a texture, order-independent
//! transparency, and alpha-tested cutouts down the mip pyramid.

use texkit::{render, Aov, Image, Rgba, Scene};

use super::{row, Figure};

const CHANNELS: &str = include_str!("../../../../scenes/material_channels.toml");
const TRANSPARENCY: &str = include_str!("../../../../scenes/transparency.toml");
const COVERAGE: &str = include_str!("../../../../scenes/alpha_coverage.toml");

pub const FIG01_CHANNELS: Figure = Figure {
    number: 1,
    name: "material_channels",
    section: "1",
    title: "One texture driving each material property in turn",
    caption: "The properties a texture simulates (seed section 1), from left to right: \
              colour, reflection (mirror squares in a diffuse sphere), gloss (polished squares \
              reflect sharply, rough ones blur the environment through its pyramid and spread \
              the highlight), transparency (see-through squares, the sphere's inside composited \
              behind them) and bump (a height field). Every channel takes a constant, a raster \
              or a procedural texture with its own filter, wrap and uv transform.",
    render: channels,
};

pub const FIG01_TRANSPARENCY: Figure = Figure {
    number: 1,
    name: "transparency",
    section: "1",
    title: "Order-independent transparency: textured planes crossing each other",
    caption: "Three half-transparent planes through one axis. Every fragment in front of the \
              nearest opaque surface is kept per sub-pixel (an A-buffer, at most 16 deep by \
              default) and composited in depth order, so each plane shows through the others \
              where it passes behind them: no sorting by object, and the same image whatever \
              order the objects are listed in (left as listed, right reversed).",
    render: transparency,
};

pub const FIG22_ALPHA_COVERAGE: Figure = Figure {
    number: 22,
    name: "alpha_coverage",
    section: "4.2",
    title: "Alpha-tested cutouts down the mip pyramid",
    caption: "A wire fence drawn with an alpha test (glTF's MASK mode, cutoff 0.5). Left, the \
              plain pyramid: averaging wires with holes takes alpha below the cutoff and the \
              fence vanishes in the distance. Right, each level's alpha scaled so that the test \
              keeps as many texels as on level 0 (Castano 2010).",
    render: alpha_coverage,
};

fn scene(text: &str) -> texkit::Result<Scene> {
    super::loaded(text)
}

fn channels() -> texkit::Result<Image<Rgba>> {
    render(&scene(CHANNELS)?, Aov::Color, &|_, _| {})
}

fn transparency() -> texkit::Result<Image<Rgba>> {
    let listed = scene(TRANSPARENCY)?;
    let mut reversed = listed.clone();
    reversed.objects.reverse();
    row(&[
        render(&listed, Aov::Color, &|_, _| {})?,
        render(&reversed, Aov::Color, &|_, _| {})?,
    ])
}

fn alpha_coverage() -> texkit::Result<Image<Rgba>> {
    let plain = scene(&COVERAGE.replace("alpha_coverage = true", "alpha_coverage = false"))?;
    row(&[
        render(&plain, Aov::Color, &|_, _| {})?,
        render(&scene(COVERAGE)?, Aov::Color, &|_, _| {})?,
    ])
}
