"""Gradients of :func:`texkit.texture`: ``texture_grad``, the backward pass
of nvdiffrast's ``dr.texture()`` on the CPU, deterministic (the same bits
on any number of threads), for every filter but ``sat``, aniso and EWA
included.

The gradient of sum(dy * texture(...)) with respect to each input:

- ``tex``: every filter is linear in its texels, so this is the exact
  transpose of the lookups. Gradients on levels above 0 reach ``tex``
  through the transpose of the pyramid's box steps (``mip=None`` or a
  :func:`texture_construct_mip` result), or stay on the user's levels
  (``mip`` a list: one gradient a level, in ``TextureGrad.mip``).
- ``uv``: bilinear's weights differentiated (nearest: None, it is flat);
  through probe placement for aniso and through the ellipse for EWA.
- ``uv_da``: through the level of detail (nvdiffrast's: log2 of the
  footprint's major singular value in texels), and for aniso and EWA the
  footprint's shape.
- ``mip_level_bias``: through the level of detail (mip-mapped modes).
- Cube maps (``boundary_mode='cube'``): ``uv`` holds directions and gets
  their gradient, through the face's uv and (for the level) its
  derivatives; ``uv_da`` (6 a lookup) through the projection's chain rule;
  taps past a face's edge send their gradient to the neighbouring face,
  and the corner rule's three texels a third each.

Kinks take one-sided derivatives: at a texel centre the cell to the
right/below, at an integer level the blend toward the next level, zero
where a clamp is in force. EWA's texel weights are the forward pass's
table; their derivative is the analytic w'(r2) of exp(-2 r2) - exp(-2).
NaN or infinite uv gives zero gradients there (the forward pass reads
the border). Details: docs/ARCHITECTURE.md, "texture/grad/: gradients".
"""

from __future__ import annotations

from collections import namedtuple
from typing import Optional

import numpy as np

from . import _native
from ._nv import _cube_levels, _pick, _prepare
from .errors import ShapeError, UnknownValueError

TextureGrad = namedtuple("TextureGrad", "tex uv uv_da mip_level_bias mip")
TextureGrad.__doc__ = """Gradients of :func:`texture_grad`: each a float32
array of its input's shape, or None for an input not given or without a
gradient in the mode; ``mip`` a list (one a level) when ``mip`` was a
list."""

_GRAD_FILTERS = {
    "nearest": "nearest",
    "linear": "bilinear",
    "linear-mipmap-nearest": "mip-nearest",
    "linear-mipmap-linear": "mip-linear",
    "aniso": "aniso",
    "ewa": "ewa",
}


def _combine(parts: list, batch: int, shape: tuple) -> np.ndarray:
    """Per-minibatch gradients as one array of minibatch ``batch``: stacked,
    or summed in order where the input broadcast (deterministic)."""
    if len(parts) == batch:
        return parts[0].reshape((1,) + shape) if batch == 1 else np.stack([p.reshape(shape) for p in parts])
    acc = parts[0].reshape(shape).copy()
    for p in parts[1:]:
        acc += p.reshape(shape)
    return acc[None]


def texture_grad(
    tex,
    uv,
    dy,
    uv_da=None,
    mip_level_bias=None,
    mip=None,
    filter_mode: str = "auto",
    boundary_mode: str = "wrap",
    max_mip_level: Optional[int] = None,
    threads: Optional[int] = None,
) -> TextureGrad:
    """The gradients of ``sum(dy * texture(tex, uv, uv_da, ...))``.

    Args:
        tex, uv, uv_da, mip_level_bias, mip, filter_mode, boundary_mode,
            max_mip_level: as :func:`texkit.texture`.
        dy: [minibatch, h, w, C], the gradient of the output.
        threads: Worker threads for this call (the result is the same
            bits on any count).

    Returns:
        :class:`TextureGrad`.
    """
    a = _prepare(tex, uv, uv_da, mip_level_bias, mip, filter_mode, boundary_mode, max_mip_level)
    if a.filter_mode not in _GRAD_FILTERS:
        raise UnknownValueError(
            f"filter_mode '{a.filter_mode}' has no gradient; expected one of: auto, {', '.join(_GRAD_FILTERS)}"
        )
    t, u, n = a.t, a.u, a.n
    c = t.shape[-1]
    g = np.asarray(dy, dtype=np.float32)
    want = (n,) + u.shape[1:3] + (c,)
    if g.shape != want:
        raise ShapeError(f"dy must have the output's shape {want}; got {g.shape}")
    kind = _GRAD_FILTERS[a.filter_mode]
    if a.cube:
        return _cube_grad(a, tex, g, kind, threads)
    mipped = kind not in ("nearest", "bilinear")
    cap = int(a.cap) if kind in ("mip-nearest", "mip-linear") else None
    want_da = a.da is not None and mipped
    want_bias = a.bias is not None and kind in ("mip-nearest", "mip-linear")
    parts = {"tex": [], "uv": [], "uv_da": [], "bias": [], "mip": []}
    for b in range(n):
        fold = None
        if not mipped:
            levels = [np.ascontiguousarray(_pick(t, b))]
        elif a.levels is not None:
            levels = [np.ascontiguousarray(_pick(t, b))] + [np.ascontiguousarray(_pick(lv, b)) for lv in a.levels]
        else:
            # texkit's pyramid (built now or by texture_construct_mip): its
            # levels' gradients are carried back to tex natively.
            built = a.mip.levels()[b if t.shape[0] > 1 else 0] if a.mip is not None else None
            levels = built or _native.build_pyramid(np.ascontiguousarray(_pick(t, b)))
            fold = "box"
        ub = np.ascontiguousarray(_pick(u, b).reshape(-1, 2))
        db = None if a.da is None else np.ascontiguousarray(_pick(a.da, b).reshape(-1, 4))
        bb = None if a.bias is None else np.ascontiguousarray(_pick(a.bias, b).reshape(-1))
        gl, uvg, gda, gb = _native.texture_grad(
            levels, ub, db, bb, np.ascontiguousarray(g[b].reshape(-1, c)), kind, a.wrap, cap, 16, threads, fold
        )
        parts["tex"].append(gl[0])
        parts["mip"].append(gl[1:])
        parts["uv"].append(uvg)
        parts["uv_da"].append(gda)
        parts["bias"].append(gb)
    gtex = _combine(parts["tex"], t.shape[0], t.shape[1:])
    if np.ndim(tex) == 3:
        gtex = gtex[0]
    guv = None if kind == "nearest" else _combine(parts["uv"], u.shape[0], u.shape[1:])
    gda = _combine(parts["uv_da"], a.da.shape[0], a.da.shape[1:]) if want_da else None
    gbias = _combine(parts["bias"], a.bias.shape[0], a.bias.shape[1:]) if want_bias else None
    mip_grads = None
    if a.levels is not None:
        mip_grads = []
        for k, (given, m) in enumerate(zip(mip, a.levels)):
            gm = _combine([p[k] for p in parts["mip"]], m.shape[0], m.shape[1:])
            mip_grads.append(gm[0] if np.ndim(given) == 3 else gm)
    return TextureGrad(
        gtex,
        guv,
        gda,
        gbias,
        mip_grads,
    )


def _cube_grad(a, tex, g: np.ndarray, kind: str, threads) -> TextureGrad:
    """texture_grad of cube-map lookups (``boundary_mode='cube'``): the
    faces' pyramids stacked, each face's level gradients carried back to
    its level 0."""
    t, u, n = a.t, a.u, a.n
    c = t.shape[-1]
    mipped = kind not in ("nearest", "bilinear")
    cap = int(a.cap) if mipped else None
    parts = {"tex": [], "uv": [], "uv_da": [], "bias": []}
    for b in range(n):
        tb = _pick(t, b)
        if not mipped:
            levels = [np.ascontiguousarray(tb.reshape(-1, tb.shape[2], c))]
        elif a.mip is not None:
            levels = a.mip.levels()[b if t.shape[0] > 1 else 0]
        else:
            levels = _cube_levels(tb)
        ub = np.ascontiguousarray(_pick(u, b).reshape(-1, 3))
        db = None if a.da is None else np.ascontiguousarray(_pick(a.da, b).reshape(-1, 6))
        bb = None if a.bias is None else np.ascontiguousarray(_pick(a.bias, b).reshape(-1))
        gl, gd, gda, gb = _native.cube_grad(levels, ub, db, bb, np.ascontiguousarray(g[b].reshape(-1, c)), kind, cap, threads)
        m = tb.shape[1]
        if len(gl) > 1:
            # Each face's pyramid adjoint on its own levels.
            faces = []
            for f in range(6):
                fl = [np.ascontiguousarray(lv[f * lv.shape[1] : (f + 1) * lv.shape[1]]) for lv in levels]
                fg = [np.ascontiguousarray(gv[f * gv.shape[1] : (f + 1) * gv.shape[1]]) for gv in gl]
                faces.append(_native.pyramid_adjoint(fl, fg))
            parts["tex"].append(np.stack(faces))
        else:
            parts["tex"].append(gl[0].reshape(6, m, m, c))
        parts["uv"].append(gd)
        parts["uv_da"].append(gda)
        parts["bias"].append(gb)
    gtex = _combine(parts["tex"], t.shape[0], t.shape[1:])
    if np.ndim(tex) == 4:
        gtex = gtex[0]
    guv = None if kind == "nearest" else _combine(parts["uv"], u.shape[0], u.shape[1:])
    gda = _combine(parts["uv_da"], a.da.shape[0], a.da.shape[1:]) if a.da is not None and mipped else None
    gbias = _combine(parts["bias"], a.bias.shape[0], a.bias.shape[1:]) if a.bias is not None and mipped else None
    return TextureGrad(gtex, guv, gda, gbias, None)
