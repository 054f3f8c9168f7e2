//! `[[lights]]`: ambient, directional and point lights.

use super::schema::*;
use super::{finite, v3};
use crate::error::{Error, Result};
use crate::scene::Light;

pub(super) fn light(l: &FileLight) -> Result<Light> {
    let color = v3(l.color.unwrap_or([1.0; 3]));
    finite("light color", &color.to_array())?;
    let need = |v: Option<V3>, key: &str| {
        let v = v.ok_or_else(|| Error::scene(format!("a {} light needs `{key}`", l.kind)))?;
        finite(key, &v)?;
        Ok::<_, Error>(v3(v))
    };
    Ok(match l.kind.as_str() {
        "ambient" => Light::Ambient { color },
        "directional" => Light::Directional {
            direction: need(l.direction, "direction")?,
            color,
        },
        "point" => Light::Point {
            position: need(l.position, "position")?,
            color,
        },
        other => return Err(Error::unknown("light type", other, &LIGHT_TYPES)),
    })
}
