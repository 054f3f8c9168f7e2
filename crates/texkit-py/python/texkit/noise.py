"""Perlin noise and the solid textures on (N, 3) points.

Noise is evaluated in f64 and returned as float64 (``perlin`` eight points
at a time, with the same bits as one at a time); with the default seed,
``perlin(kind="improved")`` is Perlin's 2002 reference: 0.13691995878400012
at (3.14, 42, 7). float32 points give float32 noise, as numpy's functions
do: ``perlin`` then computes in f32, eight points at a time with SIMD
(within 2e-6 of the f64 value at the same points, several times faster);
``fbm`` and ``turbulence`` compute in f64 and round the result.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from . import _native
from ._arrays import rows

__all__ = ["perlin", "fbm", "turbulence", "wood", "marble", "bombing"]


def _noise(points, kind: str, seed: Optional[int], octaves: int) -> np.ndarray:
    single = np.asarray(points).dtype == np.float32
    if single and kind in ("improved", "perlin1985"):
        p, lead = rows(points, 3, np.float32, "points")
        return _native.noise_f32(p, kind, seed).reshape(lead)
    p, lead = rows(points, 3, np.float64, "points")
    out = _native.noise(p, kind, seed, int(octaves)).reshape(lead)
    return out.astype(np.float32) if single else out


def perlin(points, kind: str = "improved", seed: Optional[int] = None) -> np.ndarray:
    """Gradient noise at points.

    Args:
        points: (..., 3) coordinates.
        kind: improved (Perlin 2002) or perlin1985.
        seed: A permutation seed (None: Perlin's reference permutation,
            or seed 0 for perlin1985).

    Returns:
        (...) values in about [-1, 1]: float32 for float32 points (computed
        in f32), float64 otherwise.
    """
    return _noise(points, kind, seed, 1)


def fbm(points, octaves: int = 6, seed: Optional[int] = None) -> np.ndarray:
    """Fractional Brownian motion of improved noise (lacunarity 2, gain 1/2).

    Args:
        points: (..., 3) coordinates.
        octaves: 1 to 32.
        seed: Permutation seed (None: Perlin's).

    Returns:
        (...) float64 (float32 for float32 points).
    """
    return _noise(points, "fbm", seed, octaves)


def turbulence(points, octaves: int = 6, seed: Optional[int] = None) -> np.ndarray:
    """Perlin's turbulence, the sum of |noise(2^i p)| / 2^i.

    Args:
        points: (..., 3) coordinates.
        octaves: 1 to 32.
        seed: Permutation seed (None: Perlin's).

    Returns:
        (...) float64 (float32 for float32 points), >= 0.
    """
    return _noise(points, "turbulence", seed, octaves)


def _toml(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace('"', '\\"') + '"'
    if hasattr(v, "tolist"):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


def _solid(kind: str, points, params: dict) -> np.ndarray:
    p, lead = rows(points, 3, np.float32, "points")
    text = f'solid = "{kind}"\n' + "".join(f"{k} = {_toml(v)}\n" for k, v in params.items())
    return _native.solid(p, text).reshape(tuple(lead) + (4,))


def wood(points, **params: Any) -> np.ndarray:
    """The seed's wood: rings of x^2 + y^2 (light brown, dark brown,
    yellow), with a scene file's keys (ring_width, axis, noise, frequency,
    colors).

    Returns:
        (..., 4) linear RGBA.
    """
    return _solid("wood", points, params)


def marble(points, **params: Any) -> np.ndarray:
    """Perlin's marble, sin(x f + k turbulence(p)) through a colour ramp
    (frequency, turbulence, colors).

    Returns:
        (..., 4) linear RGBA.
    """
    return _solid("marble", points, params)


def bombing(points, **params: Any) -> np.ndarray:
    """Spheres of random size and place (cell, density, min_radius,
    max_radius, seed, holes, base, colors); holes have alpha 0.

    Returns:
        (..., 4) linear RGBA.
    """
    return _solid("bombing", points, params)
