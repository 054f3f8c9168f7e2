//! `texkit compare`: render a scene once per filter (or surface-detail
//! technique) and measure each render against a ground truth.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use texkit::compare::{
    compare, detail_reference, parse_details, parse_filters, Comparison, Variant,
};
use texkit::image::write_bytes_atomically;
use texkit::metrics::heat_map;
use texkit::render::MAX_SPP;
use texkit::{ColorSpace, Derivatives, Image, Rgba, Scene};

use crate::args::library;

use crate::outputs::Outputs;
use crate::progress::Tiles;

/// Compare filters on a scene against a supersampled (or given) reference,
/// or with --details, surface-detail techniques against the height fields
/// as displaced geometry with shadow rays.
///
/// Prints, per filter, the RMSE and PSNR in linear light, the SSIM of the
/// sRGB luma, the milliseconds a frame (the fastest of --runs) and
/// Mpixel/s. With --out, writes each render, the reference, an error heat
/// map per filter (black = 0, white = --heat-scale) and compare.html.
#[derive(clap::Args)]
pub struct Args {
    /// The scene file.
    scene: PathBuf,
    /// Filters, comma separated; a key=value item is an option of the filter
    /// before it (nearest,trilinear,aniso,max_aniso=8,ewa).
    #[arg(long, default_value = "nearest,bilinear,trilinear,aniso,ewa,sat")]
    filters: String,
    /// Compare surface-detail techniques instead (bump,normal,horizon,
    /// parallax,pom,relief) on the materials with a height field; the
    /// reference is the displaced geometry at --reference-spp (capped at 8).
    #[arg(long)]
    details: Option<String>,
    /// Reference: N x N sub-pixels, each supersampled up to 4 x 4 more
    /// where its footprint covers several texels (bilinear on level 0).
    #[arg(long, default_value_t = 16, conflicts_with = "reference")]
    reference_spp: u32,
    /// Reference image instead (.exr for linear float; .png is sRGB).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Directory for the images and compare.html.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Timed renders per filter; the fastest is reported.
    #[arg(long, default_value_t = 1)]
    runs: u32,
    /// The error that maps to white in the heat maps (linear light).
    #[arg(long, default_value_t = 0.1)]
    heat_scale: f32,
    /// Print JSON instead of the table.
    #[arg(long)]
    json: bool,
    /// Screen derivatives of the filters' renders: exact or quad (default:
    /// the scene's); the reference always takes the exact ones.
    #[arg(long, value_parser = library::<Derivatives>)]
    derivatives: Option<Derivatives>,
}

pub fn run(a: Args) -> Result<()> {
    let mut scene = Scene::load(&a.scene)?;
    texkit::render::bake_environments(&mut scene)?;
    if let Some(d) = a.derivatives {
        scene.output.derivatives = d;
    }
    let variants: Vec<Variant> = match &a.details {
        Some(list) => parse_details(list)?
            .into_iter()
            .map(Variant::Detail)
            .collect(),
        None => parse_filters(&a.filters)?
            .into_iter()
            .map(Variant::Filter)
            .collect(),
    };
    if !(a.heat_scale > 0.0 && a.heat_scale.is_finite()) {
        bail!(
            "--heat-scale must be a positive number, not {}",
            a.heat_scale
        );
    }
    let reference = match &a.reference {
        Some(path) => Image::<Rgba>::load(path, ColorSpace::Srgb)
            .with_context(|| format!("reading the reference {}", path.display()))?,
        None if a.details.is_some() => {
            let spp = a.reference_spp.clamp(1, 8);
            eprintln!(
                "reference: displaced geometry, {spp} x {spp} samples a pixel, shadow rays ..."
            );
            let tiles = Tiles::new("reference tiles");
            let r = detail_reference(&scene, spp, &|d, t| tiles.update(d, t))?;
            let secs = tiles.finish();
            eprintln!("reference: {secs:.1} s");
            r
        }
        None => {
            if !(1..=MAX_SPP).contains(&a.reference_spp) {
                bail!(
                    "--reference-spp {} is out of range; expected 1 to {MAX_SPP}",
                    a.reference_spp
                );
            }
            let mut s = scene.clone();
            s.output.spp = a.reference_spp;
            // Stage lines on stderr in every mode (stdout holds the table or
            // the JSON); the bar shows on a terminal.
            eprintln!(
                "reference: {0} x {0} sub-pixels, up to {1} x {1} samples a pixel ...",
                a.reference_spp,
                4 * a.reference_spp
            );
            let tiles = Tiles::new("reference tiles");
            let r = texkit::render_reference(&s, 4 * a.reference_spp, &|d, t| tiles.update(d, t))?;
            let secs = tiles.finish();
            eprintln!("reference: {secs:.1} s");
            r
        }
    };
    let total = variants.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows = compare(&scene, &variants, &reference, a.runs, &|f| {
        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        eprintln!("[{k}/{total}] rendering with {f}");
    })?;
    if a.json {
        println!("{}", json(&rows));
    } else {
        print!("{}", table(&rows));
    }
    if let Some(dir) = &a.out {
        write_outputs(dir, &reference, &rows, a.heat_scale)?;
        eprintln!("wrote {}", dir.join("compare.html").display());
    }
    Ok(())
}

fn table(rows: &[Comparison]) -> String {
    let mut s = format!(
        "{:<28} {:>8} {:>8} {:>7} {:>10} {:>9}\n",
        "render", "RMSE", "PSNR dB", "SSIM", "ms/frame", "Mpixel/s"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:<28} {:>8.4} {:>8.2} {:>7.4} {:>10.1} {:>9.1}",
            r.variant.to_string(),
            r.rmse,
            r.psnr,
            r.ssim,
            r.ms,
            r.mpixels_per_s
        );
    }
    s
}

/// A JSON number; non-finite values (PSNR of identical images) as strings.
fn number(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        format!("\"{x}\"")
    }
}

fn json(rows: &[Comparison]) -> String {
    let items: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{{\"{}\": \"{}\", \"rmse\": {}, \"psnr\": {}, \"ssim\": {}, \"ms\": {}, \"mpixels_per_s\": {}}}",
                match r.variant {
                    Variant::Filter(_) => "filter",
                    Variant::Detail(_) => "detail",
                },
                r.variant,
                number(r.rmse),
                number(r.psnr),
                number(r.ssim),
                number(r.ms),
                number(r.mpixels_per_s)
            )
        })
        .collect();
    format!("[\n  {}\n]", items.join(",\n  "))
}

/// A file name for a filter: `ewa,max_aniso=8` -> `ewa_max_aniso-8`.
fn file_stem(r: &Comparison) -> String {
    r.variant.to_string().replace(',', "_").replace('=', "-")
}

fn write_outputs(
    dir: &Path,
    reference: &Image<Rgba>,
    rows: &[Comparison],
    heat: f32,
) -> Result<()> {
    // All or nothing (see `outputs`); an earlier run's files are the
    // images its compare.html shows.
    let earlier = earlier_images(&dir.join("compare.html"));
    let mut out = Outputs::new(dir, "compare", move |n| {
        matches!(n, "reference.png" | "reference.exr" | "compare.html")
            || earlier.iter().any(|e| e == n)
    })?;
    reference.save(out.file("reference.png"), ColorSpace::Srgb)?;
    reference.save_exr(out.file("reference.exr"))?;
    let mut cells = String::new();
    for r in rows {
        let stem = file_stem(r);
        r.image
            .save(out.file(&format!("{stem}.png")), ColorSpace::Srgb)?;
        heat_map(&r.image, reference, heat)?
            .save(out.file(&format!("{stem}_error.png")), ColorSpace::Srgb)?;
        let _ = writeln!(
            cells,
            "<tr><td><b>{f}</b><br>RMSE {rmse:.4}<br>PSNR {psnr:.2} dB<br>SSIM {ssim:.4}<br>{ms:.1} ms, {mp:.1} Mpixel/s</td>\
             <td><img src=\"{stem}.png\"></td><td><img src=\"{stem}_error.png\"></td></tr>",
            f = r.variant,
            rmse = r.rmse,
            psnr = r.psnr,
            ssim = r.ssim,
            ms = r.ms,
            mp = r.mpixels_per_s
        );
    }
    let html = format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>texkit compare</title>\n\
         <style>body{{font-family:sans-serif;background:#111;color:#eee}}img{{max-width:45vw;image-rendering:pixelated}}td{{vertical-align:top;padding:6px}}</style></head>\n\
         <body><h1>Renders against the reference</h1>\n\
         <p>Errors in linear light; the heat maps run from black (0) to white ({heat}).</p>\n\
         <table><tr><td><b>reference</b></td><td><img src=\"reference.png\"></td><td></td></tr>\n{cells}</table>\n\
         <pre>{}</pre></body></html>\n",
        table(rows)
    );
    write_bytes_atomically(&out.file("compare.html"), html.as_bytes())?;
    out.commit()?;
    Ok(())
}

/// The image files an earlier compare.html shows (none if it is absent).
fn earlier_images(html: &Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(html) else {
        return Vec::new();
    };
    text.split("<img src=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .filter(|n| !n.contains('/') && !n.contains('\\') && n.ends_with(".png"))
        .map(str::to_string)
        .collect()
}
