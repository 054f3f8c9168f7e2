"""texkit.jax: jax.jit and jax.grad through the custom VJP, against
texkit.texture_grad and JAX's check_grads."""

import os

import numpy as np
import pytest

# test.sh sets TEXKIT_REQUIRE_ALL: there a missing jax fails instead of skipping.
jax = __import__("jax") if os.environ.get("TEXKIT_REQUIRE_ALL") else pytest.importorskip("jax")
import jax.numpy as jnp  # noqa: E402
from jax.test_util import check_grads  # noqa: E402

import texkit  # noqa: E402
import texkit.jax as tj  # noqa: E402


def test_jit_grad_equals_texture_grad():
    rng = np.random.default_rng(0)
    tex = rng.random((1, 16, 16, 3)).astype(np.float32)
    uv = rng.random((1, 4, 5, 2)).astype(np.float32)
    da = ((rng.random((1, 4, 5, 4)) - 0.5) * 0.3).astype(np.float32)
    for mode in ("linear", "linear-mipmap-linear", "aniso", "ewa"):
        def loss(t, u, d):
            return (tj.texture(t, u, d, filter_mode=mode) ** 2).sum()

        g = jax.jit(jax.grad(loss, argnums=(0, 1, 2)))(tex, uv, da)
        out = texkit.texture(tex, uv, da, filter_mode=mode)
        want = texkit.texture_grad(tex, uv, 2 * out, uv_da=da, filter_mode=mode)
        np.testing.assert_allclose(np.asarray(g[0]), want.tex, atol=1e-6)
        np.testing.assert_allclose(np.asarray(g[1]), want.uv, atol=1e-5)
        if want.uv_da is not None:
            np.testing.assert_allclose(np.asarray(g[2]), want.uv_da, atol=1e-5)
        else:
            assert not np.asarray(g[2]).any()


def test_check_grads():
    # float32 with a step of 1e-3 and tolerances of 1e-2, on lookups a third
    # of the way between texel centres (no kink within the step).
    i = np.arange(4, dtype=np.float32)
    u = np.broadcast_to((i[None, :] * 2 + 0.85) / 8, (3, 4))
    v = np.broadcast_to((i[:3, None] * 2 + 1.1) / 8, (3, 4))
    uv = jnp.asarray(np.stack([u, v], -1)[None])
    tex = jnp.asarray(np.random.default_rng(1).random((1, 8, 8, 2)).astype(np.float32) * 0.6 + 0.2)
    bias = jnp.full((1, 3, 4), 0.3, jnp.float32)
    check_grads(lambda t, w: tj.texture(t, w, filter_mode="linear"), (tex, uv), order=1, modes=["rev"], eps=1e-3, atol=1e-2, rtol=1e-2)
    check_grads(lambda t, w, b: tj.texture(t, w, None, b, filter_mode="linear-mipmap-linear"), (tex, uv, bias), order=1, modes=["rev"], eps=1e-3, atol=1e-2, rtol=1e-2)


def test_list_mip_levels_get_gradients():
    tex = np.random.default_rng(2).random((1, 8, 8, 4)).astype(np.float32)
    levels = [jnp.asarray(lv[None]) for lv in texkit._native.build_pyramid(tex[0])[1:]]
    uv = jnp.asarray(np.random.default_rng(3).random((1, 4, 4, 2)).astype(np.float32))
    bias = jnp.full((1, 4, 4), 1.5, jnp.float32)
    g = jax.grad(lambda ls: tj.texture(tex, uv, None, bias, mip=ls).sum())(levels)
    assert [x.shape for x in g] == [x.shape for x in levels]
    assert float(g[0].sum()) > 0 and float(g[1].sum()) > 0
