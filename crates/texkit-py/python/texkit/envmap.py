"""Environment maps on arrays: conversions between sphere, cube (a 4N x 3N
horizontal cross seen from inside, -z in the middle), cylinder and latlong
(2 : 1) layouts, filtered lookups, and diffuse irradiance.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from . import _native
from ._arrays import optional_rows, rgba_image, rows

__all__ = ["convert", "irradiance", "sh9", "sample", "KINDS"]

KINDS = ("sphere", "cube", "cylinder", "latlong")


def convert(image, kind: str, to: str, size: int, filter: str = "trilinear") -> np.ndarray:
    """Resamples an environment map into another layout, each texel
    filtered over its footprint.

    Args:
        image: (H, W, C) linear texels laid out as ``kind``.
        kind: sphere, cube, cylinder or latlong.
        to: The layout to make.
        size: A cube's face, the others' height (a sphere's side).
        filter: The source's filter (cube maps: nearest, bilinear,
            trilinear, aniso).

    Returns:
        (h, w, 4) float32.
    """
    return _native.env_convert(rgba_image(image), kind, to, int(size), filter)


def irradiance(image, kind: str, method: str = "sh9", to: Optional[str] = None, size: int = 32) -> np.ndarray:
    """The diffuse map E(n) / pi of an environment map.

    Args:
        image: (H, W, C) linear texels laid out as ``kind``.
        kind: sphere, cube, cylinder or latlong.
        method: sh9 (Ramamoorthi & Hanrahan 2001) or exact.
        to: Output layout (default: ``kind``).
        size: Output size.

    Returns:
        (h, w, 4) float32.
    """
    return _native.env_irradiance(rgba_image(image), kind, method, to or kind, int(size))


def sh9(image, kind: str) -> np.ndarray:
    """The nine spherical-harmonic coefficients L_lm of the lighting.

    Returns:
        (9, 3) float32 in the order (0,0), (1,-1), (1,0), (1,1), (2,-2),
        (2,-1), (2,0), (2,1), (2,2).
    """
    return _native.env_sh9(rgba_image(image), kind)


def sample(image, kind: str, dirs, ddx=None, ddy=None, filter: str = "trilinear") -> np.ndarray:
    """Filtered lookups by direction.

    Args:
        image: (H, W, C) linear texels laid out as ``kind``.
        kind: sphere, cube, cylinder or latlong.
        dirs: (..., 3) directions (any length).
        ddx: (..., 3) derivatives of the directions along x, or None.
        ddy: (..., 3) along y, or None.
        filter: nearest, bilinear, trilinear, aniso (and ewa, sat, convolve
            for the 2D layouts).

    Returns:
        (..., 4) float32; zero or NaN directions give transparent black.
    """
    d, lead = rows(dirs, 3, np.float32, "dirs")
    dx = optional_rows(ddx, 3, np.float32, "ddx", lead)
    dy = optional_rows(ddy, 3, np.float32, "ddy", lead)
    return _native.env_sample(rgba_image(image), kind, d, dx, dy, filter).reshape(tuple(lead) + (4,))
