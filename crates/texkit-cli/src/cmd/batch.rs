//! `texkit batch`: batch work on a Dask cluster, which is Python's
//! `texkit.distributed` (Dask is a Python engine). This command runs that
//! module with the interpreter in `TEXKIT_PYTHON` (default `python3`),
//! which must have the package with its Dask extra: `pip install
//! 'texkit[dask]'`. Its arguments go to the module as they are;
//! `texkit --threads N batch ...` becomes the module's `--threads N`, the
//! texkit threads of each local worker.

use anyhow::{bail, Context, Result};

/// Batch work on a Dask cluster: `maketx` over a texture library, `render`
/// frames or tiles, `sample` a Parquet table. Runs Python's
/// `texkit.distributed` (needs `pip install 'texkit[dask]'`; the
/// interpreter is TEXKIT_PYTHON, else python3). `texkit batch maketx
/// --help` shows each command's options.
#[derive(clap::Args)]
pub struct Args {
    /// maketx DIR_OR_GLOB --out DIR | render SCENE (--frames F.json |
    /// --tiles NxM) -o OUT | sample TEXTURE TABLE -o OUT; each with
    /// --scheduler tcp://HOST:PORT or --workers N.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, required = true)]
    args: Vec<String>,
}

/// Imports the module, or exits with one line naming the install.
const BOOTSTRAP: &str = "import sys
try:
    import texkit.distributed as d
    d._distributed()
except ImportError as e:
    sys.exit(\"texkit batch: needs the Python package with Dask: pip install 'texkit[dask]' (\" + str(e).splitlines()[0] + \")\")
sys.exit(d.main(sys.argv[1:]))";

pub fn run(a: Args, threads: Option<usize>) -> Result<()> {
    let python = std::env::var("TEXKIT_PYTHON").unwrap_or_else(|_| "python3".into());
    let mut args = a.args.clone();
    if let Some(n) = threads {
        // After the command's name, where the module's parser takes it.
        args.splice(1..1, ["--threads".to_string(), n.to_string()]);
    }
    let status = std::process::Command::new(&python)
        .arg("-c")
        .arg(BOOTSTRAP)
        .args(&args)
        .status()
        .with_context(|| {
            format!("texkit batch runs Python's texkit.distributed, and {python} could not be started; install Python 3 with `pip install 'texkit[dask]'` or set TEXKIT_PYTHON")
        })?;
    match status.code() {
        Some(0) => Ok(()),
        // The module has said why on stderr, in one line: no second one.
        Some(code) => std::process::exit(code),
        None => bail!(
            "batch {}: Python was stopped by a signal ({status})",
            a.args[0]
        ),
    }
}
