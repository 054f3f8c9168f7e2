"""nvdiffrast's ``dr.texture()`` on the CPU.

Same positional order, argument names, shapes and modes as nvdiffrast:
``texture(tex, uv, uv_da=None, mip_level_bias=None, mip=None,
filter_mode='auto', boundary_mode='wrap', max_mip_level=None)`` with
``tex`` [minibatch, H, W, C], ``uv`` [minibatch, h, w, 2], ``uv_da``
[minibatch, h, w, 4] as (du/dX, du/dY, dv/dX, dv/dY), ``mip_level_bias``
[minibatch, h, w]; filter modes nearest, linear, linear-mipmap-nearest,
linear-mipmap-linear (and texkit's aniso, ewa, sat); boundary modes wrap,
clamp, zero. As nvdiffrast: the mip level is 0.5 log2 of the footprint's
larger squared axis in texels (its major singular value), plus the bias
(the bias alone without ``uv_da``), clamped to [0, max_mip_level];
linear-mipmap-nearest reads level floor(D); the pyramid is 2 x 2 box
averages down to 1 x 1; 'clamp' clamps to the edge texels' centres,
'zero' reads zeros outside.

Costs: ``nearest`` and ``linear`` read the caller's float32 array in place
(no copy, no pyramid), so a texture that changes every training step costs
nothing extra. The mip-mapped modes build the pyramid on every call unless
``mip=texture_construct_mip(tex)`` is passed, which builds it once (rebuild
it when the texture changes: it holds every level, level 0 included).
There is no implicit cache keyed on the array: it would go stale after an
in-place update.

Differences: no gradients (texkit is not differentiable); no cube maps
(``boundary_mode='cube'`` is refused; :mod:`texkit.envmap` samples cube
maps); any number of channels; texture sizes need not be powers of two
(nvdiffrast raises "Mip-map size error" for odd sizes with mip-maps; texkit
accepts them, halving with floor to 1 x 1).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from . import _native
from .errors import ShapeError, UnknownValueError

_FILTERS = ("auto", "nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear", "aniso", "ewa", "sat")
_BOUNDARIES = {"wrap": "repeat", "clamp": "clamp", "zero": "border"}


class TextureMip:
    """A texture's pyramid built once by :func:`texture_construct_mip`, for
    ``texture(..., mip=...)``."""

    __slots__ = ("shape", "max_mip_level", "_natives")

    def __init__(self, shape, max_mip_level, natives):
        self.shape = shape
        self.max_mip_level = max_mip_level
        self._natives = natives

    def __repr__(self) -> str:
        return f"TextureMip(shape={self.shape}, max_mip_level={self.max_mip_level})"


def _texture_array(tex) -> np.ndarray:
    t = np.asarray(tex, dtype=np.float32)
    if t.ndim == 3:
        t = t[None]
    if t.ndim != 4 or 0 in t.shape:
        raise ShapeError(f"tex must have shape [minibatch, H, W, C]; got {np.shape(tex)}")
    return t


def _natives(t: np.ndarray) -> list:
    """Per minibatch entry, per group of four channels: a texture with its pyramid."""
    out = []
    for b in range(t.shape[0]):
        groups = []
        for g in range(0, t.shape[3], 4):
            chunk = np.zeros(t.shape[1:3] + (4,), dtype=np.float32)
            k = min(4, t.shape[3] - g)
            chunk[..., :k] = t[b, ..., g : g + k]
            groups.append(_native.Texture.from_float(chunk))
        out.append(groups)
    return out


def texture_construct_mip(tex, max_mip_level: Optional[int] = None) -> TextureMip:
    """Builds ``tex``'s pyramid once, for ``texture(..., mip=...)`` (as
    nvdiffrast's ``texture_construct_mip``).

    Args:
        tex: [minibatch, H, W, C] (or [H, W, C]) float32 texels.
        max_mip_level: Largest level the lookups may use (None: all).
    """
    if max_mip_level is not None and int(max_mip_level) < 0:
        raise ShapeError(f"max_mip_level must be >= 0; got {max_mip_level}")
    t = _texture_array(tex)
    return TextureMip(t.shape, max_mip_level, _natives(t))


def _batch(a: Optional[np.ndarray], n: int, name: str):
    if a is not None and a.shape[0] not in (1, n):
        raise ShapeError(f"{name}'s minibatch {a.shape[0]} does not broadcast to {n}")


def texture(
    tex,
    uv,
    uv_da=None,
    mip_level_bias=None,
    mip: Optional[TextureMip] = None,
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
            (du/dX, du/dY, dv/dX, dv/dY).
        mip_level_bias: [minibatch, h, w] added to each lookup's mip level
            (the level itself without ``uv_da``).
        mip: The pyramid from :func:`texture_construct_mip` (None: built
            on this call for the mip-mapped modes).
        filter_mode: auto (linear-mipmap-linear with uv_da or a bias, else
            linear), nearest, linear, linear-mipmap-nearest,
            linear-mipmap-linear, or texkit's aniso, ewa, sat.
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
    t = _texture_array(tex)
    u = np.asarray(uv, dtype=np.float32)
    if u.ndim != 4 or u.shape[-1] != 2:
        raise ShapeError(f"uv must have shape [minibatch, h, w, 2]; got {np.shape(uv)}")
    da = None
    if uv_da is not None:
        da = np.asarray(uv_da, dtype=np.float32)
        if da.shape[1:] != u.shape[1:-1] + (4,) or da.ndim != 4:
            raise ShapeError(f"uv_da must have shape {u.shape[:-1] + (4,)}; got {da.shape}")
    bias = None
    if mip_level_bias is not None:
        bias = np.asarray(mip_level_bias, dtype=np.float32)
        if bias.ndim != 3 or bias.shape[1:] != u.shape[1:3]:
            raise ShapeError(f"mip_level_bias must have shape {u.shape[:-1]}; got {bias.shape}")
    if filter_mode == "auto":
        filter_mode = "linear-mipmap-linear" if da is not None or bias is not None else "linear"
    if "mipmap" in filter_mode and da is None and bias is None:
        raise ShapeError(f"filter_mode '{filter_mode}' needs uv_da or mip_level_bias")
    if filter_mode in ("aniso", "ewa", "sat") and da is None:
        raise ShapeError(f"filter_mode '{filter_mode}' needs uv_da")
    if max_mip_level is not None and int(max_mip_level) < 0:
        raise ShapeError(f"max_mip_level must be >= 0; got {max_mip_level}")
    if mip is not None:
        if not isinstance(mip, TextureMip):
            raise ShapeError(f"mip must come from texkit.texture_construct_mip; got {type(mip).__name__}")
        if mip.shape != t.shape:
            raise ShapeError(
                f"mip was built for a texture of shape {mip.shape}; tex has shape {t.shape}: "
                "build it again with texture_construct_mip(tex)"
            )
        if mip.max_mip_level is not None:
            max_mip_level = mip.max_mip_level if max_mip_level is None else min(max_mip_level, mip.max_mip_level)
    if max_mip_level == 0 and "mipmap" in filter_mode:
        filter_mode = "linear"
    n = max(t.shape[0], u.shape[0])
    _batch(t, n, "tex")
    _batch(u, n, "uv")
    _batch(da, n, "uv_da")
    _batch(bias, n, "mip_level_bias")
    h, w, c = t.shape[1], t.shape[2], t.shape[3]
    wrap = _BOUNDARIES[boundary_mode]
    zero = [0.0, 0.0, 0.0, 0.0]
    out = np.empty((n,) + u.shape[1:3] + (c,), dtype=np.float32)
    pick = lambda a, b: a[b if a.shape[0] > 1 else 0]  # noqa: E731
    if filter_mode in ("nearest", "linear"):
        # The caller's texels, read in place.
        kind = "nearest" if filter_mode == "nearest" else "bilinear"
        for b in range(n):
            tb = np.ascontiguousarray(pick(t, b))
            ub = np.ascontiguousarray(pick(u, b).reshape(-1, 2))
            out[b] = _native.sample_texels(tb, ub, kind, wrap, zero).reshape(out.shape[1:])
        return out
    natives = mip._natives if mip is not None else _natives(t)
    top = float(np.floor(np.log2(max(w, h))))
    cap = top if max_mip_level is None else min(top, float(max_mip_level))
    for b in range(n):
        ub = np.ascontiguousarray(pick(u, b).reshape(-1, 2))
        db = None if da is None else np.ascontiguousarray(pick(da, b).reshape(-1, 4))
        if "mipmap" in filter_mode:
            # nvdiffrast's level (bias and clamps included), and isotropic
            # footprints whose level of detail is exactly it: the lane form
            # of trilinear then blends the same two levels.
            bb = None if bias is None else np.ascontiguousarray(pick(bias, b).reshape(-1))
            level, dx, dy = _native.nv_levels(db, bb, w, h, cap, filter_mode == "linear-mipmap-nearest")
        elif filter_mode in ("aniso", "ewa", "sat"):
            dx = np.ascontiguousarray(db[:, [0, 2]])
            dy = np.ascontiguousarray(db[:, [1, 3]])
        for gi, native in enumerate(natives[b] if len(natives) > 1 else natives[0]):
            g = 4 * gi
            k = min(4, c - g)
            if filter_mode == "linear-mipmap-nearest":
                r = native.sample_at_levels(ub, level, "floor", wrap, zero)
            elif filter_mode == "linear-mipmap-linear":
                r = native.sample(ub, dx, dy, "trilinear,lod=component", wrap, zero)
            else:
                r = native.sample(ub, dx, dy, filter_mode, wrap, zero)
            out[b].reshape(-1, c)[:, g : g + k] = r[:, :k]
    return out
