//! `texkit serve`: the browser playground.

use std::path::PathBuf;

use anyhow::Result;

/// Serve the interactive playground: a page (embedded in the binary) whose
/// renders the texkit engine makes on this machine.
///
/// It listens on 127.0.0.1 (the address is printed); open it in a browser.
/// --scenes adds the .toml files of a folder to the built-in scenes.
#[derive(clap::Args)]
pub struct Args {
    /// The port (0 picks a free one).
    #[arg(long, default_value_t = 8000)]
    port: u16,
    /// The address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// A folder of scene files to offer too.
    #[arg(long)]
    scenes: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    crate::serve::serve(a.port, &a.host, a.scenes.as_deref())
}
