"""``texkit.torch``: :func:`texkit.texture` as a differentiable PyTorch
function, a drop-in for ``nvdiffrast.torch.texture`` on the CPU.

``texture(tex, uv, uv_da=None, mip_level_bias=None, mip=None,
filter_mode='auto', boundary_mode='wrap', max_mip_level=None)`` takes
nvdiffrast's arguments, shapes and modes (see :func:`texkit.texture`) as
CPU tensors and returns a float32 tensor; its backward pass is
:func:`texkit.texture_grad`, deterministic on any number of threads.
Gradients reach ``tex``, ``uv``, ``uv_da``, ``mip_level_bias`` and the
tensors of a ``mip`` list; through a :func:`texture_construct_mip` result
they reach ``tex`` (the pyramid's adjoint). Inputs of other float dtypes
are computed in float32 and get gradients of their own dtype.

Needs ``pip install 'texkit[torch]'``; ``import texkit`` does not import
torch.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import torch

from . import _grad, _nv
from .errors import ShapeError

__all__ = ["texture", "texture_construct_mip"]


def _np(x: Optional[torch.Tensor], name: str):
    if x is None:
        return None
    if not isinstance(x, torch.Tensor):
        return np.asarray(x, dtype=np.float32)
    if x.device.type != "cpu":
        raise ShapeError(f"{name} is on {x.device}; texkit runs on the CPU: pass {name}.cpu()")
    return x.detach().to(torch.float32).contiguous().numpy()


def _back(g: Optional[np.ndarray], like: Optional[torch.Tensor]):
    if g is None or not isinstance(like, torch.Tensor):
        return None
    return torch.from_numpy(np.ascontiguousarray(g)).to(like.dtype)


class _Texture(torch.autograd.Function):
    @staticmethod
    def forward(ctx, opts, tex, uv, uv_da, bias, *levels):
        prebuilt, filter_mode, boundary_mode, max_mip_level = opts
        arrays = [_np(tex, "tex"), _np(uv, "uv"), _np(uv_da, "uv_da"), _np(bias, "mip_level_bias")]
        mips = [_np(m, f"mip[{k}]") for k, m in enumerate(levels)]
        mip = mips if levels else prebuilt
        out = _nv.texture(arrays[0], arrays[1], arrays[2], arrays[3], mip, filter_mode, boundary_mode, max_mip_level)
        ctx.opts = opts
        ctx.arrays = arrays
        ctx.mips = mips
        ctx.inputs = (tex, uv, uv_da, bias) + tuple(levels)
        return torch.from_numpy(out)

    @staticmethod
    def backward(ctx, dy):
        prebuilt, filter_mode, boundary_mode, max_mip_level = ctx.opts
        tex, uv, uv_da, bias = ctx.arrays
        mip = ctx.mips if ctx.mips else prebuilt
        g = _grad.texture_grad(
            tex, uv, _np(dy, "dy"), uv_da, bias, mip, filter_mode, boundary_mode, max_mip_level
        )
        ins = ctx.inputs
        out = [None, _back(g.tex, ins[0]), _back(g.uv, ins[1]), _back(g.uv_da, ins[2]), _back(g.mip_level_bias, ins[3])]
        out += [_back(m, i) for m, i in zip(g.mip or [], ins[4:])]
        return tuple(out)


def texture(
    tex,
    uv,
    uv_da=None,
    mip_level_bias=None,
    mip=None,
    filter_mode: str = "auto",
    boundary_mode: str = "wrap",
    max_mip_level: Optional[int] = None,
) -> torch.Tensor:
    """nvdiffrast.torch.texture on the CPU, differentiable (see the module
    docs and :func:`texkit.texture`)."""
    levels = tuple(mip) if isinstance(mip, (list, tuple)) else ()
    prebuilt = None if levels else mip
    opts = (prebuilt, filter_mode, boundary_mode, max_mip_level)
    return _Texture.apply(opts, tex, uv, uv_da, mip_level_bias, *levels)


def texture_construct_mip(tex, max_mip_level: Optional[int] = None, cube_mode: bool = False) -> _nv.TextureMip:
    """nvdiffrast.torch.texture_construct_mip: ``tex``'s pyramid built once
    (from its values now; build it again after changing ``tex``)."""
    return _nv.texture_construct_mip(_np(tex, "tex"), max_mip_level, cube_mode)
