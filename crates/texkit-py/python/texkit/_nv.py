"""nvdiffrast's ``dr.texture()`` on the CPU.

Same positional order, argument names, shapes and modes as nvdiffrast:
``texture(tex, uv, uv_da=None, mip_level_bias=None, mip=None,
filter_mode='auto', boundary_mode='wrap', max_mip_level=None)`` with
``tex`` [minibatch, H, W, C], ``uv`` [minibatch, h, w, 2], ``uv_da``
[minibatch, h, w, 4] as (du/dX, du/dY, dv/dX, dv/dY), ``mip_level_bias``
[minibatch, h, w]; filter modes nearest, linear, linear-mipmap-nearest,
linear-mipmap-linear (and texkit's aniso, ewa, sat); boundary modes wrap,
clamp, zero and cube. As nvdiffrast: the mip level is log2 of the
footprint's major singular value in texels (texkit's ``lod=major``), plus
the bias (the bias alone without ``uv_da``), clamped to [0,
max_mip_level]; linear-mipmap-nearest reads level floor(D); the pyramid is
2 x 2 box averages down to 1 x 1; 'clamp' clamps to the edge texels'
centres, 'zero' reads zeros outside.

Cube maps (``boundary_mode='cube'``): ``tex`` [minibatch, 6, N, N, C] with
the faces in OpenGL's order (+x, -x, +y, -y, +z, -z), ``uv`` [minibatch, h,
w, 3] directions, ``uv_da`` [minibatch, h, w, 6] as (dx/dX, dx/dY, dy/dX,
dy/dY, dz/dX, dz/dY); the four nvdiffrast filter modes. Filtering is
seamless across edges (texkit's cube sampling, :mod:`texkit.envmap`); the
missing texel at a corner is the mean of the other three, as nvdiffrast;
the level comes from the footprint on the face.

Costs: ``nearest`` and ``linear`` read the caller's float32 array in place
(no copy, no pyramid), so a texture that changes every training step costs
nothing extra. The mip-mapped modes build the pyramid on every call unless
``mip=texture_construct_mip(tex)`` is passed, which builds it once (rebuild
it when the texture changes: it holds every level, level 0 included).
There is no implicit cache keyed on the array: it would go stale after an
in-place update.

``mip`` may also be a list of the levels above 0, each [minibatch, H_k,
W_k, C] (or [H_k, W_k, C]) and half the one below, as nvdiffrast's custom
mip stacks; the lookups then read no level past the last one given.

Gradients: :func:`texkit.texture_grad` (numpy), :func:`texkit.torch.texture`
and :func:`texkit.jax.texture` (autograd) differentiate these lookups.

Differences: any number of
channels; texture sizes need not be powers of two (nvdiffrast raises
"Mip-map size error" for odd sizes with mip-maps; texkit accepts them,
halving with floor to 1 x 1); infinite derivatives read level 0 on 2D
textures (nvdiffrast: the last level).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from . import _native
from .errors import ShapeError, UnknownValueError

_FILTERS = ("auto", "nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear", "aniso", "ewa", "sat")
_BOUNDARIES = {"wrap": "repeat", "clamp": "clamp", "zero": "border"}
_CUBE_FILTERS = ("nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear")


class TextureMip:
    """A texture's pyramid built once by :func:`texture_construct_mip`, for
    ``texture(..., mip=...)``."""

    __slots__ = ("shape", "max_mip_level", "cube", "_natives", "_tex", "_levels")

    def __init__(self, shape, max_mip_level, cube, natives, tex=None):
        self.shape = shape
        self.max_mip_level = max_mip_level
        self.cube = cube
        self._natives = natives
        self._tex = tex
        self._levels = None

    def levels(self) -> list:
        """Per minibatch entry, the pyramid's levels as [H_k, W_k, C]
        float32 arrays, level 0 first (built on first use); a cube map's
        as [6 N_k, N_k, C], its faces stacked."""
        if self._levels is None:
            build = _cube_levels if self.cube else lambda t: _native.build_pyramid(np.ascontiguousarray(t))
            self._levels = [build(t) for t in self._tex]
        return self._levels

    def __repr__(self) -> str:
        return f"TextureMip(shape={self.shape}, max_mip_level={self.max_mip_level}, cube_mode={self.cube})"


def _texture_array(tex, cube: bool) -> np.ndarray:
    t = np.asarray(tex, dtype=np.float32)
    if t.ndim == (4 if cube else 3):
        t = t[None]
    if cube:
        if t.ndim != 5 or t.shape[1] != 6 or t.shape[2] != t.shape[3] or 0 in t.shape:
            raise ShapeError(f"a cube map tex must have shape [minibatch, 6, N, N, C]; got {np.shape(tex)}")
    elif t.ndim != 4 or 0 in t.shape:
        raise ShapeError(f"tex must have shape [minibatch, H, W, C]; got {np.shape(tex)}")
    return t


def _cube_levels(faces: np.ndarray) -> list:
    """The pyramid of each of a cube map's faces [6, N, N, C] (box, as the
    forward pass builds them), the faces of each level stacked: [6 N_k,
    N_k, C]."""
    per = [_native.build_pyramid(np.ascontiguousarray(f)) for f in faces]
    return [np.concatenate([p[k] for p in per], axis=0) for k in range(len(per[0]))]


def _groups(a: np.ndarray, g: int) -> np.ndarray:
    """Channels g .. g + 4 of ``a`` (texels last), zero-padded to four."""
    chunk = np.zeros(a.shape[:-1] + (4,), dtype=np.float32)
    k = min(4, a.shape[-1] - g)
    chunk[..., :k] = a[..., g : g + k]
    return chunk


def _natives(t: np.ndarray, cube: bool) -> list:
    """Per minibatch entry, per group of four channels: a texture (or a
    cube map) with its pyramid."""
    out = []
    for b in range(t.shape[0]):
        groups = []
        for g in range(0, t.shape[-1], 4):
            chunk = _groups(t[b], g)
            groups.append(_native.CubeTexture.from_faces(chunk) if cube else _native.Texture.from_float(chunk))
        out.append(groups)
    return out


def _mip_list(t: np.ndarray, mip) -> list:
    """The user's levels above 0 as [minibatch, H_k, W_k, C] float32,
    checked against ``t`` [minibatch, H, W, C]."""
    levels = []
    h, w = t.shape[1], t.shape[2]
    most = int(np.floor(np.log2(max(h, w))))
    if len(mip) > most:
        raise ShapeError(f"{len(mip)} mip levels for a {h} x {w} texture; it has at most {most} above level 0")
    for k, m in enumerate(mip, start=1):
        a = np.asarray(m, dtype=np.float32)
        if a.ndim == 3:
            a = a[None]
        h, w = max(h // 2, 1), max(w // 2, 1)
        if a.ndim != 4 or a.shape[1:] != (h, w, t.shape[3]):
            raise ShapeError(f"mip level {k} must have shape [minibatch, {h}, {w}, {t.shape[3]}] (half the level below); got {np.shape(m)}")
        if a.shape[0] not in (1, t.shape[0]):
            raise ShapeError(f"mip level {k}'s minibatch {a.shape[0]} does not match tex's {t.shape[0]}")
        levels.append(a)
    return levels


def _list_natives(t: np.ndarray, levels: list) -> list:
    """Natives over tex and the user's levels, padded to 1 x 1 with box
    levels that the lookups never read (the cap stops at the last given)."""
    out = []
    for b in range(t.shape[0]):
        stack = [t[b]] + [lv[b if lv.shape[0] > 1 else 0] for lv in levels]
        h, w = stack[-1].shape[:2]
        if (h, w) != (1, 1):
            stack += _native.build_pyramid(np.ascontiguousarray(stack[-1]))[1:]
        groups = []
        for g in range(0, t.shape[-1], 4):
            groups.append(_native.Texture.from_float_levels([np.ascontiguousarray(_groups(s, g)) for s in stack]))
        out.append(groups)
    return out


def texture_construct_mip(tex, max_mip_level: Optional[int] = None, cube_mode: bool = False) -> TextureMip:
    """Builds ``tex``'s pyramid once, for ``texture(..., mip=...)`` (as
    nvdiffrast's ``texture_construct_mip``).

    Args:
        tex: [minibatch, H, W, C] (or [H, W, C]) float32 texels; with
            ``cube_mode``, [minibatch, 6, N, N, C].
        max_mip_level: Largest level the lookups may use (None: all).
        cube_mode: Whether ``tex`` is a cube map.
    """
    if max_mip_level is not None and int(max_mip_level) < 0:
        raise ShapeError(f"max_mip_level must be >= 0; got {max_mip_level}")
    t = _texture_array(tex, bool(cube_mode))
    return TextureMip(t.shape, max_mip_level, bool(cube_mode), _natives(t, bool(cube_mode)), t.copy())


def _batch(a: Optional[np.ndarray], n: int, name: str):
    if a is not None and a.shape[0] not in (1, n):
        raise ShapeError(f"{name}'s minibatch {a.shape[0]} does not broadcast to {n}")


def _pick(a, b):
    """Minibatch entry ``b`` of ``a``, broadcasting a minibatch of 1."""
    return a[b if a.shape[0] > 1 else 0]


class _Call:
    """The checked arguments of one :func:`texture` or ``texture_grad``
    call."""

    __slots__ = ("t", "u", "da", "bias", "mip", "levels", "filter_mode", "cube", "wrap", "cap", "top", "n")


def _prepare(tex, uv, uv_da, mip_level_bias, mip, filter_mode, boundary_mode, max_mip_level) -> _Call:
    if filter_mode not in _FILTERS:
        raise UnknownValueError(f"unknown filter_mode '{filter_mode}'; expected one of: {', '.join(_FILTERS)}")
    cube = boundary_mode == "cube"
    if boundary_mode not in _BOUNDARIES and not cube:
        raise UnknownValueError(f"unknown boundary_mode '{boundary_mode}'; expected one of: wrap, clamp, zero, cube")
    if cube and filter_mode not in _CUBE_FILTERS + ("auto",):
        raise UnknownValueError(f"filter_mode '{filter_mode}' has no cube map form; expected one of: auto, {', '.join(_CUBE_FILTERS)}")
    t = _texture_array(tex, cube)
    u = np.asarray(uv, dtype=np.float32)
    dims = 3 if cube else 2
    if u.ndim != 4 or u.shape[-1] != dims:
        raise ShapeError(f"uv must have shape [minibatch, h, w, {dims}]; got {np.shape(uv)}")
    da = None
    if uv_da is not None:
        da = np.asarray(uv_da, dtype=np.float32)
        if da.shape[1:] != u.shape[1:-1] + (2 * dims,) or da.ndim != 4:
            raise ShapeError(f"uv_da must have shape {u.shape[:-1] + (2 * dims,)}; got {da.shape}")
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
    levels = None
    if isinstance(mip, (list, tuple)):
        if cube:
            raise ShapeError("a list of mip levels is for 2D textures; cube maps take texture_construct_mip(tex, cube_mode=True)")
        levels = _mip_list(t, mip)
        given = len(levels)
        max_mip_level = given if max_mip_level is None else min(int(max_mip_level), given)
    elif mip is not None:
        if not isinstance(mip, TextureMip):
            raise ShapeError(f"mip must come from texkit.texture_construct_mip or be a list of levels; got {type(mip).__name__}")
        if mip.cube != cube:
            raise ShapeError(f"mip was built with cube_mode={mip.cube}; this call has boundary_mode '{boundary_mode}'")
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
    for k, lv in enumerate(levels or [], start=1):
        _batch(lv, n, f"mip level {k}")
    h, w = t.shape[-3], t.shape[-2]
    c = _Call()
    c.t, c.u, c.da, c.bias, c.mip, c.levels = t, u, da, bias, mip, levels
    c.filter_mode, c.cube, c.wrap, c.n = filter_mode, cube, _BOUNDARIES.get(boundary_mode), n
    c.top = float(np.floor(np.log2(max(w, h))))
    c.cap = c.top if max_mip_level is None else min(c.top, float(max_mip_level))
    return c


def texture(
    tex,
    uv,
    uv_da=None,
    mip_level_bias=None,
    mip=None,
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
        mip: The pyramid from :func:`texture_construct_mip`, or a list of
            the levels above 0 (None: built on this call for the
            mip-mapped modes).
        filter_mode: auto (linear-mipmap-linear with uv_da or a bias, else
            linear), nearest, linear, linear-mipmap-nearest,
            linear-mipmap-linear, or texkit's aniso, ewa, sat.
        boundary_mode: wrap, clamp, zero or cube (see the module docs for
            the cube map shapes).
        max_mip_level: Largest mip level used (None: all).

    Returns:
        [minibatch, h, w, C] float32.
    """
    a = _prepare(tex, uv, uv_da, mip_level_bias, mip, filter_mode, boundary_mode, max_mip_level)
    t, u, da, bias, n, filter_mode, cap, top = a.t, a.u, a.da, a.bias, a.n, a.filter_mode, a.cap, a.top
    h, w, c = t.shape[-3], t.shape[-2], t.shape[-1]
    out = np.empty((n,) + u.shape[1:3] + (c,), dtype=np.float32)
    pick = _pick
    if a.cube:
        natives = mip._natives if mip is not None else _natives(t, True)
        for b in range(n):
            ub = np.ascontiguousarray(pick(u, b).reshape(-1, 3))
            db = None if da is None else np.ascontiguousarray(pick(da, b).reshape(-1, 6))
            bb = None if bias is None else np.ascontiguousarray(pick(bias, b).reshape(-1))
            ob = out[b].reshape(-1, c)
            for gi, native in enumerate(natives[b] if len(natives) > 1 else natives[0]):
                k = min(4, c - 4 * gi)
                ob[:, 4 * gi : 4 * gi + k] = native.sample_nv(ub, db, bb, filter_mode, cap)[:, :k]
        return out
    wrap = a.wrap
    zero = [0.0, 0.0, 0.0, 0.0]
    if filter_mode in ("nearest", "linear"):
        # The caller's texels, read in place.
        kind = "nearest" if filter_mode == "nearest" else "bilinear"
        for b in range(n):
            tb = np.ascontiguousarray(pick(t, b))
            ub = np.ascontiguousarray(pick(u, b).reshape(-1, 2))
            _native.sample_texels(tb, ub, kind, wrap, zero, out[b].reshape(-1, c))
        return out
    if a.levels is not None:
        natives = _list_natives(t, a.levels)
    else:
        natives = mip._natives if mip is not None else _natives(t, False)
    # nvdiffrast's level rule is texkit's lod=major: with uv_da alone and
    # no cap below the pyramid's top, the Jacobians go to the lane form of
    # trilinear as they are.
    direct = filter_mode != "linear-mipmap-linear" or (bias is None and cap >= top)
    for b in range(n):
        ub = np.ascontiguousarray(pick(u, b).reshape(-1, 2))
        db = None if da is None else np.ascontiguousarray(pick(da, b).reshape(-1, 4))
        if "mipmap" in filter_mode and not direct or filter_mode == "linear-mipmap-nearest":
            # nvdiffrast's level (bias and clamps included), and isotropic
            # footprints whose level of detail is exactly it: the lane form
            # of trilinear then blends the same two levels.
            bb = None if bias is None else np.ascontiguousarray(pick(bias, b).reshape(-1))
            level, dx, dy = _native.nv_levels(db, bb, w, h, cap, filter_mode == "linear-mipmap-nearest")
        ob = out[b].reshape(-1, c)
        for gi, native in enumerate(natives[b] if len(natives) > 1 else natives[0]):
            g = 4 * gi
            k = min(4, c - g)
            # Results straight into the output when it has four channels.
            into = ob if c == 4 else None
            if filter_mode == "linear-mipmap-nearest":
                r = native.sample_at_levels(ub, level, "floor", wrap, zero)
            elif filter_mode == "linear-mipmap-linear" and not direct:
                r = native.sample(ub, dx, dy, "trilinear,lod=component", wrap, zero, into)
            elif filter_mode == "linear-mipmap-linear":
                r = native.sample(ub, None, None, "trilinear,lod=major", wrap, zero, into, db)
            else:
                r = native.sample(ub, None, None, filter_mode, wrap, zero, into, db)
            if r is not ob:
                ob[:, g : g + k] = r[:, :k]
    return out
