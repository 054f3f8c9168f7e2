//! Frame times of workload W1 (`scenes/w1.toml`) with one filter: the
//! minimum and median of N renders after a warm-up one. On a noisy machine
//! the minimum is the steadier figure for A/B runs of two builds; the
//! criterion bench (`benches/render.rs`) gives the documented medians.
//!
//! `cargo run --release -p texkit --example w1_frames -- trilinear 40`
//! (any filter name; default 40 frames), then optionally the derivatives,
//! `exact` (default) or `quad`. `scripts/w1_instructions.sh` counts its
//! instructions a frame.

use std::process::ExitCode;
use std::time::Instant;

use texkit::{render, Aov, Derivatives, Filter, Scene};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("trilinear", String::as_str);
    let filter: Filter = match name.parse() {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let frames: usize = match args.get(2).map(|s| s.parse()) {
        None => 40,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("frames must be a positive integer");
            return ExitCode::FAILURE;
        }
    };
    let derivatives: Derivatives = match args.get(3).map_or(Ok(Derivatives::Exact), |s| s.parse()) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/w1.toml");
    let mut scene = match Scene::load(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    scene.output.derivatives = derivatives;
    for t in &mut scene.textures {
        *t = t.clone().with_filter(filter);
    }
    let frame = || {
        let t = Instant::now();
        std::hint::black_box(render(&scene, Aov::Color, &|_, _| {}).expect("W1 renders"));
        t.elapsed().as_secs_f64() * 1e3
    };
    frame();
    let mut ms: Vec<f64> = (0..frames).map(|_| frame()).collect();
    ms.sort_by(f64::total_cmp);
    println!(
        "w1 {name} ({derivatives} derivatives): {:.2} ms min, {:.2} ms median of {frames}",
        ms[0],
        ms[frames / 2]
    );
    ExitCode::SUCCESS
}
