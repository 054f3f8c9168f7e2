//! Parsers that turn flag values into library types, so clap reports the
//! library's own message ("unknown filter 'x'; expected one of: ..."), and
//! the CSV input and output of `sample` and `noise`.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{Context, Result};

/// The text of `path` (a regular file, [`texkit::limits::read_input_text`]),
/// or of standard input for `-`, at most the library's input limit.
pub fn read_input(path: &Path) -> Result<String> {
    if path != Path::new("-") {
        return Ok(texkit::limits::read_input_text(path)?);
    }
    let mut text = String::new();
    std::io::stdin()
        .take(texkit::limits::MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)
        .context("cannot read standard input")?;
    if text.len() as u64 > texkit::limits::MAX_INPUT_BYTES {
        anyhow::bail!("standard input is larger than the input limit of 4 GiB");
    }
    Ok(text)
}

/// Writes `text` to `path` (atomically) or to standard output.
pub fn write_output(path: Option<&PathBuf>, text: &str) -> Result<()> {
    match path {
        Some(path) => texkit::image::write_bytes_atomically(path, text.as_bytes())?,
        None => std::io::stdout()
            .lock()
            .write_all(text.as_bytes())
            .context("cannot write standard output")?,
    }
    Ok(())
}

/// A clap value parser for any type whose `FromStr` error says what is valid.
pub fn library<T>(s: &str) -> Result<T, String>
where
    T: FromStr<Err = texkit::Error>,
{
    s.parse().map_err(|e: texkit::Error| e.to_string())
}

/// A point or vector written x,y,z; `what` names the flag in errors.
pub fn parse_point(s: &str, what: &str) -> Result<texkit::glam::Vec3> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .with_context(|| format!("{what} '{s}'; expected x,y,z (finite numbers)"))?;
    match v[..] {
        [x, y, z] => Ok(texkit::glam::Vec3::new(x, y, z)),
        _ => anyhow::bail!("{what} '{s}'; expected three numbers x,y,z"),
    }
}
