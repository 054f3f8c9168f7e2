"""nvdiffrast's ``dr.texture()`` on the CPU.

Same argument names, shapes and modes: ``tex`` [minibatch, H, W, C],
``uv`` [minibatch, h, w, 2], ``uv_da`` [minibatch, h, w, 4] as
(du/dX, du/dY, dv/dX, dv/dY); filter modes nearest, linear,
linear-mipmap-nearest, linear-mipmap-linear (and texkit's aniso, ewa,
sat); boundary modes wrap, clamp, zero. As nvdiffrast: the mip level is
0.5 log2 of the footprint's larger squared axis in texels (its major
singular value), clamped to [0, max_mip_level]; linear-mipmap-nearest
reads level floor(D); the pyramid is 2 x 2 box averages down to 1 x 1;
'clamp' clamps to the edge texels' centres, 'zero' reads zeros outside.

Differences: no gradients (texkit is not differentiable); no cube maps here
(``boundary_mode='cube'``; use :mod:`texkit.envmap`); no ``mip_level_bias``
or precomputed ``mip``; any number of channels (looked up four at a time).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from . import _native
from .errors import ShapeError, UnknownValueError

_FILTERS = ("auto", "nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear", "aniso", "ewa", "sat")
_BOUNDARIES = {"wrap": "repeat", "clamp": "clamp", "zero": "border"}


def _level(uv_da: np.ndarray, w: int, h: int) -> np.ndarray:
    """nvdiffrast's mip level: 0.5 log2 of the major axis squared."""
    dsdx, dsdy = uv_da[:, 0] * w, uv_da[:, 1] * w
    dtdx, dtdy = uv_da[:, 2] * h, uv_da[:, 3] * h
    a = dsdx * dsdx + dtdx * dtdx
    b = dsdy * dsdy + dtdy * dtdy
    c = dsdx * dsdy + dtdx * dtdy
    major = 0.5 * (a + b) + np.sqrt(0.25 * (a - b) ** 2 + c * c)
    with np.errstate(divide="ignore", invalid="ignore"):
        level = 0.5 * np.log2(major)
    return np.nan_to_num(level, nan=0.0, neginf=0.0, posinf=1e9).astype(np.float32)


def texture(
    tex,
    uv,
    uv_da=None,
    filter_mode: str = "auto",
    boundary_mode: str = "wrap",
    max_mip_level: Optional[int] = None,
) -> np.ndarray:
    """Texture sampling with nvdiffrast's interface, in linear float32.

    Args:
        tex: [minibatch, H, W, C] (or [H, W, C]) float32 texels.
            Broadcasting is supported along the minibatch axis.
        uv: [minibatch, h, w, 2] texture coordinates.
        uv_da: [minibatch, h, w, 4] image-space derivatives
            (du/dX, du/dY, dv/dX, dv/dY); needed by the mipmap modes.
        filter_mode: auto (linear-mipmap-linear with uv_da, else linear),
            nearest, linear, linear-mipmap-nearest, linear-mipmap-linear,
            or texkit's aniso, ewa, sat.
        boundary_mode: wrap, clamp or zero.
        max_mip_level: Largest mip level used (None: all).

    Returns:
        [minibatch, h, w, C] float32.
    """
    if filter_mode not in _FILTERS:
        raise UnknownValueError(f"unknown filter_mode '{filter_mode}'; expected one of: {', '.join(_FILTERS)}")
    if boundary_mode == "cube":
        raise UnknownValueError("boundary_mode 'cube' is not supported by texkit.texture; use texkit.envmap for cube maps")
    if boundary_mode not in _BOUNDARIES:
        raise UnknownValueError(f"unknown boundary_mode '{boundary_mode}'; expected one of: wrap, clamp, zero")
    t = np.asarray(tex, dtype=np.float32)
    if t.ndim == 3:
        t = t[None]
    u = np.asarray(uv, dtype=np.float32)
    if t.ndim != 4 or t.shape[1] == 0 or t.shape[2] == 0 or t.shape[3] == 0:
        raise ShapeError(f"tex must have shape [minibatch, H, W, C]; got {np.shape(tex)}")
    if u.ndim != 4 or u.shape[-1] != 2:
        raise ShapeError(f"uv must have shape [minibatch, h, w, 2]; got {np.shape(uv)}")
    da = None
    if uv_da is not None:
        da = np.asarray(uv_da, dtype=np.float32)
        if da.shape != u.shape[:-1] + (4,):
            raise ShapeError(f"uv_da must have shape {u.shape[:-1] + (4,)}; got {da.shape}")
    if filter_mode == "auto":
        filter_mode = "linear-mipmap-linear" if da is not None else "linear"
    if "mipmap" in filter_mode or filter_mode in ("aniso", "ewa", "sat"):
        if da is None:
            raise ShapeError(f"filter_mode '{filter_mode}' needs uv_da")
    if max_mip_level is not None and int(max_mip_level) < 0:
        raise ShapeError(f"max_mip_level must be >= 0; got {max_mip_level}")
    if max_mip_level == 0 and "mipmap" in filter_mode:
        filter_mode = "linear"
    n = max(t.shape[0], u.shape[0])
    for name, m in (("tex", t.shape[0]), ("uv", u.shape[0])):
        if m not in (1, n):
            raise ShapeError(f"{name}'s minibatch {m} does not broadcast to {n}")
    if da is not None and da.shape[0] not in (1, n):
        raise ShapeError(f"uv_da's minibatch {da.shape[0]} does not broadcast to {n}")
    h, w, c = t.shape[1], t.shape[2], t.shape[3]
    wrap = _BOUNDARIES[boundary_mode]
    out = np.empty((n,) + u.shape[1:3] + (c,), dtype=np.float32)
    for b in range(n):
        tb = t[b if t.shape[0] > 1 else 0]
        ub = np.ascontiguousarray(u[b if u.shape[0] > 1 else 0].reshape(-1, 2))
        db = None if da is None else np.ascontiguousarray(da[b if da.shape[0] > 1 else 0].reshape(-1, 4))
        level = None
        if "mipmap" in filter_mode:
            level = _level(db, w, h)
            top = np.floor(np.log2(max(w, h)))
            cap = top if max_mip_level is None else min(top, float(max_mip_level))
            level = np.clip(level, 0.0, cap).astype(np.float32)
        for g in range(0, c, 4):
            chunk = np.zeros((h, w, 4), dtype=np.float32)
            k = min(4, c - g)
            chunk[..., :k] = tb[..., g : g + k]
            native = _native.Texture.from_float(chunk)
            zero = [0.0, 0.0, 0.0, 0.0]
            if filter_mode == "nearest":
                r = native.sample(ub, None, None, "nearest", wrap, zero)
            elif filter_mode == "linear":
                r = native.sample(ub, None, None, "bilinear", wrap, zero)
            elif filter_mode in ("aniso", "ewa", "sat"):
                dx = np.ascontiguousarray(db[:, [0, 2]])
                dy = np.ascontiguousarray(db[:, [1, 3]])
                r = native.sample(ub, dx, dy, filter_mode, wrap, zero)
            else:
                blend = "floor" if filter_mode == "linear-mipmap-nearest" else "linear"
                r = native.sample_at_levels(ub, level, blend, wrap, zero)
            out[b].reshape(-1, c)[:, g : g + k] = r[:, :k]
    return out
