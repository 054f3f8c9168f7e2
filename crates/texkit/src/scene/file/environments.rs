//! `[[environments]]`: maps read from files, or described for
//! `render::bake_environments` to make from the scene.

use super::schema::*;
use super::{v3, Files};
use crate::envmap::{EnvironmentMap, Generate};
use crate::error::{Error, Result};
use crate::scene::{PendingEnvironment, Scene};
use crate::texture::FilterOptions;

/// Environment `e`: read from its file, or described for
/// `render::bake_environments` to make from the scene.
pub(super) fn environment(e: &FileEnvironment, dir: &Files) -> Result<PendingEnvironment> {
    let filter: Option<FilterOptions> = e.filter.as_deref().map(str::parse).transpose()?;
    match (&e.file, &e.generate) {
        (Some(file), None) => {
            let kind = e
                .kind
                .as_deref()
                .map(str::parse)
                .transpose()?
                .unwrap_or_default();
            let map = EnvironmentMap::load(dir.path(file)?, kind)?;
            Ok(PendingEnvironment::Loaded(match filter {
                Some(f) => map.with_filter(f)?,
                None => map,
            }))
        }
        (None, Some(g)) => {
            if e.kind.is_some() {
                return Err(Error::invalid_environment(
                    "environment",
                    "`kind` is the layout of a file; a generated map has generate.kind",
                ));
            }
            Ok(PendingEnvironment::Generate {
                name: e.name.clone(),
                generate: Generate {
                    kind: g.kind.parse()?,
                    center: v3(g.center),
                    size: g.size.unwrap_or(128),
                },
                filter,
            })
        }
        _ => Err(Error::invalid_environment(
            "environment",
            "give `file` or `generate` (one of them)",
        )),
    }
}

/// Environment `e` of the scene file, added to `scene` (or to its pending
/// environments).
pub(super) fn add(scene: &mut Scene, e: &FileEnvironment, dir: &Files) -> Result<()> {
    let pending =
        environment(e, dir).map_err(|err| err.in_scene(&format!("environment '{}'", e.name)))?;
    match pending {
        PendingEnvironment::Loaded(map) => {
            scene.add_environment(map);
        }
        generate => scene.pending_environments.push(generate),
    }
    Ok(())
}
