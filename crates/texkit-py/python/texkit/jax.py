"""``texkit.jax``: :func:`texkit.texture` as a differentiable JAX function.

``texture(tex, uv, uv_da=None, mip_level_bias=None, mip=None,
filter_mode='auto', boundary_mode='wrap', max_mip_level=None)`` takes
nvdiffrast's arguments and shapes (see :func:`texkit.texture`) as JAX
arrays and returns float32. It is a ``jax.custom_vjp`` whose forward and
backward passes (:func:`texkit.texture_grad`) run on the host through
``jax.pure_callback``, so it works under ``jax.jit``, ``jax.grad`` and
``jax.vjp``. ``mip`` may be a list of arrays (each gets a gradient) or a
:func:`texkit.texture_construct_mip` result (gradients reach ``tex``). The
modes are static: changing them retraces.

Needs ``pip install 'texkit[jax]'``; ``import texkit`` does not import jax.
"""

from __future__ import annotations

from typing import Optional

import jax
import jax.numpy as jnp
import numpy as np

from . import _grad, _nv

__all__ = ["texture"]


def _out_shape(tex, uv, cube: bool) -> tuple:
    tb = 1 if np.ndim(tex) == (4 if cube else 3) else np.shape(tex)[0]
    return (max(tb, np.shape(uv)[0]),) + tuple(np.shape(uv)[1:3]) + (np.shape(tex)[-1],)


def _host(x):
    return None if x is None else np.asarray(x, dtype=np.float32)


def texture(
    tex,
    uv,
    uv_da=None,
    mip_level_bias=None,
    mip=None,
    filter_mode: str = "auto",
    boundary_mode: str = "wrap",
    max_mip_level: Optional[int] = None,
):
    """nvdiffrast's texture() in JAX, differentiable (see the module
    docs)."""
    levels = list(mip) if isinstance(mip, (list, tuple)) else None
    prebuilt = None if levels is not None else mip
    shape = jax.ShapeDtypeStruct(_out_shape(tex, uv, boundary_mode == "cube"), jnp.float32)

    def host_mip(ls):
        return [_host(m) for m in ls] if ls is not None else prebuilt

    def forward(tex, uv, da, bias, ls):
        return _nv.texture(_host(tex), _host(uv), _host(da), _host(bias), host_mip(ls), filter_mode, boundary_mode, max_mip_level)

    def backward(tex, uv, da, bias, ls, dy):
        g = _grad.texture_grad(
            _host(tex), _host(uv), _host(dy), _host(da), _host(bias), host_mip(ls), filter_mode, boundary_mode, max_mip_level
        )

        def filled(v, like):
            return np.zeros(np.shape(like), np.float32) if v is None else np.asarray(v, np.float32)

        gl = None if ls is None else [filled(v, m) for v, m in zip(g.mip or [None] * len(ls), ls)]
        return (
            filled(g.tex, tex),
            filled(g.uv, uv),
            None if da is None else filled(g.uv_da, da),
            None if bias is None else filled(g.mip_level_bias, bias),
            gl,
        )

    def shapes(*xs):
        return jax.tree_util.tree_map(lambda x: jax.ShapeDtypeStruct(np.shape(x), jnp.float32), xs)

    @jax.custom_vjp
    def f(tex, uv, da, bias, ls):
        return jax.pure_callback(forward, shape, tex, uv, da, bias, ls, vmap_method="sequential")

    def f_fwd(tex, uv, da, bias, ls):
        return f(tex, uv, da, bias, ls), (tex, uv, da, bias, ls)

    def f_bwd(res, dy):
        tex, uv, da, bias, ls = res
        out = shapes(tex, uv, da, bias, ls)
        g = jax.pure_callback(backward, out, tex, uv, da, bias, ls, dy, vmap_method="sequential")
        # Cotangents in the inputs' own dtypes.
        return jax.tree_util.tree_map(lambda gi, x: gi.astype(jnp.result_type(x)), g, res)

    f.defvjp(f_fwd, f_bwd)
    as_f32 = lambda x: None if x is None else jnp.asarray(x)  # noqa: E731
    return f(
        jnp.asarray(tex),
        jnp.asarray(uv),
        as_f32(uv_da),
        as_f32(mip_level_bias),
        None if levels is None else [jnp.asarray(m) for m in levels],
    )
