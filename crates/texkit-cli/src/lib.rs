//! The `texkit` command line as a library: one module per subcommand in
//! `cmd/`, the gallery's figures, the progress bar and the playground
//! server. The binary (`main.rs`) is the clap front end over it; the
//! library exists so that the `query` fuzz target (`fuzz/`) can drive the
//! server's query parser. It is not a stable API.

pub mod args;
pub mod cmd;
pub mod gallery;
pub mod outputs;
pub mod progress;
pub mod serve;
