//! `texkit`: the command line of the texkit texturing engine.

use clap::{Parser, Subcommand};
use texkit_cli::cmd;

/// texkit: texture mapping, filtering and mip-mapping on the CPU.
#[derive(Parser)]
#[command(name = "texkit", version = version(), about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads (default: one per core; at most 4 a core, 256 in all).
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// Memory budget: work estimated to need more is refused before it
    /// starts (e.g. 512M, 16G; default: TEXKIT_MAX_MEMORY, else 8G).
    #[arg(long, global = true, value_name = "BYTES")]
    max_memory: Option<String>,
}

#[derive(Subcommand)]
enum Command {
    Bake(cmd::bake::Args),
    Batch(cmd::batch::Args),
    Compare(cmd::compare::Args),
    Envmap(cmd::envmap::Args),
    Gallery(cmd::gallery::Args),
    Maketx(cmd::maketx::Args),
    Mipmap(cmd::mipmap::Args),
    Noise(cmd::noise::Args),
    Normalmap(cmd::normalmap::Args),
    Render(cmd::render::Args),
    Sample(cmd::sample::Args),
    Serve(cmd::serve::Args),
    Warp(cmd::warp::Args),
}

/// The version, the lookup path in use (`simd: avx2+fma`, or `simd:
/// portable (TEXKIT_SIMD=off)`) and the memory budget with where it came
/// from (`TEXKIT_MAX_MEMORY`, the 8 GiB default, or a process limit below
/// it): bug reports need all three.
fn version() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        let budget =
            texkit::limits::budget_in_force().map_or_else(|e| e.to_string(), |b| b.to_string());
        format!(
            "{} (simd: {}; memory budget: {budget})",
            env!("CARGO_PKG_VERSION"),
            texkit::texture::simd_path()
        )
    })
}

fn main() -> std::process::ExitCode {
    // Before parsing, so that `--version` never names a path it ignored.
    if let Err(e) = texkit::cpu::simd_disabled_by_env() {
        eprintln!("texkit: error: {e}");
        return std::process::ExitCode::FAILURE;
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return usage_error(e),
    };
    texkit_cli::progress::install();
    let budget = match &cli.max_memory {
        Some(m) => texkit::limits::parse_bytes(m).and_then(texkit::limits::set_memory_budget),
        None => texkit::limits::memory_budget().map(drop),
    };
    if let Err(e) = budget {
        eprintln!("texkit: error: {e}");
        return std::process::ExitCode::FAILURE;
    }
    if let Some(n) = cli.threads {
        if let Err(e) = texkit::limits::check_threads(n) {
            eprintln!("texkit: error: {e}");
            return std::process::ExitCode::FAILURE;
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("texkit: cannot set up {n} threads: {e}");
            return std::process::ExitCode::FAILURE;
        }
    }
    let result = match cli.command {
        Command::Bake(a) => cmd::bake::run(a),
        Command::Batch(a) => cmd::batch::run(a, cli.threads),
        Command::Compare(a) => cmd::compare::run(a),
        Command::Envmap(a) => cmd::envmap::run(a),
        Command::Gallery(a) => cmd::gallery::run(a),
        Command::Maketx(a) => cmd::maketx::run(a),
        Command::Mipmap(a) => cmd::mipmap::run(a),
        Command::Noise(a) => cmd::noise::run(a),
        Command::Normalmap(a) => cmd::normalmap::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Sample(a) => cmd::sample::run(a),
        Command::Serve(a) => cmd::serve::run(a),
        Command::Warp(a) => cmd::warp::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("texkit: error: {}", report(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

/// Help and version as clap prints them; a usage error as one line (what
/// is wrong and the valid values, without the usage block), status 2.
fn usage_error(e: clap::Error) -> std::process::ExitCode {
    use clap::error::ErrorKind as K;
    if matches!(
        e.kind(),
        K::DisplayHelp | K::DisplayVersion | K::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let text = e.render().to_string();
    let parts: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("Usage:") && !l.starts_with("For more information")
        })
        .map(|l| l.trim_start_matches("error: "))
        .collect();
    let mut line = String::new();
    for p in parts {
        if !line.is_empty() {
            line.push_str(if line.ends_with(':') { " " } else { "; " });
        }
        line.push_str(p);
    }
    eprintln!(
        "texkit: error: {} (texkit --help lists the commands and options)",
        texkit::error::one_line(&line)
    );
    std::process::ExitCode::from(2)
}

/// An error and its causes, each cause added only when the text so far
/// does not already say it (texkit's errors include their cause).
fn report(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.is_empty() {
            text = part;
        } else if !text.contains(&part) {
            text = format!("{text}: {part}");
        }
    }
    texkit::error::one_line(&text)
}
