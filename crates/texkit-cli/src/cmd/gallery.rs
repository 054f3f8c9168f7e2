//! `texkit gallery`: reproduce the seed's figures.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};

use crate::gallery;
use crate::outputs::Outputs;

/// Render the figures of the lecture notes "Texturing" (Sikachev & König)
/// from built-in inputs, each as DIR/figNN_name.png, plus DIR/index.html
/// with a caption naming the seed's section.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder (created if missing).
    #[arg(long, short, default_value = "gallery")]
    out: PathBuf,
    /// Render only the figures whose file name contains this text (e.g. fig22).
    #[arg(long)]
    only: Option<String>,
}

pub fn run(a: Args) -> Result<()> {
    let figures: Vec<_> = gallery::FIGURES
        .iter()
        .filter(|f| a.only.as_deref().is_none_or(|o| f.file_name().contains(o)))
        .collect();
    if figures.is_empty() {
        let names: Vec<String> = gallery::FIGURES.iter().map(|f| f.file_name()).collect();
        anyhow::bail!(
            "no figure matches '{}'; the figures are: {}",
            a.only.unwrap_or_default(),
            names.join(", ")
        );
    }
    // All or nothing (see `outputs`). A whole run replaces every figure
    // file (`figNN_*.png`, so also those of figures since renamed); an
    // `--only` run replaces its own and lists in index.html every current
    // figure whose file is there.
    let whole = a.only.is_none();
    let mut out = Outputs::new(&a.out, "gallery", move |n| {
        n == "index.html" || (whole && is_figure_file(n))
    })?;
    let start = Instant::now();
    for f in &figures {
        let t = Instant::now();
        let img = (f.render)().with_context(|| format!("rendering {}", f.file_name()))?;
        img.save_png(out.file(&f.file_name()), texkit::ColorSpace::Srgb)?;
        println!(
            "{:<28} {:>4} x {:<4} {:>7.1} ms  {}",
            f.file_name(),
            img.width(),
            img.height(),
            t.elapsed().as_secs_f64() * 1e3,
            f.title
        );
    }
    let index = out.final_path("index.html");
    let shown: Vec<_> = gallery::FIGURES
        .iter()
        .filter(|f| {
            figures.iter().any(|g| g.file_name() == f.file_name())
                || a.out.join(f.file_name()).is_file()
        })
        .collect();
    texkit::image::write_bytes_atomically(
        &out.file("index.html"),
        gallery::index_html(&shown).as_bytes(),
    )?;
    out.commit()?;
    println!(
        "{} figures in {:.2} s; open {}",
        figures.len(),
        start.elapsed().as_secs_f64(),
        index.display()
    );
    Ok(())
}

/// Whether `name` is a gallery figure's file: `figNN_name.png`.
fn is_figure_file(name: &str) -> bool {
    name.strip_prefix("fig")
        .and_then(|r| r.strip_suffix(".png"))
        .is_some_and(|r| {
            r.len() > 3
                && r.as_bytes()[..2].iter().all(u8::is_ascii_digit)
                && r.as_bytes()[2] == b'_'
        })
}
