"""texkit.texture against nvdiffrast's documented semantics."""

import numpy as np
import pytest

import texkit
from texkit import errors


def grid(h, w):
    """A [1, h, w, 3] texture whose texel (i, j) is (i, j, i + 10 j)."""
    j, i = np.mgrid[0:h, 0:w].astype(np.float32)
    return np.stack([i, j, i + 10 * j], -1)[None]


def uv_of(points):
    return np.asarray(points, np.float32).reshape(1, 1, -1, 2)


def test_linear_at_texel_centres_and_nearest():
    tex = grid(4, 4)
    uv = uv_of([[(i + 0.5) / 4, (j + 0.5) / 4] for j in range(4) for i in range(4)])
    out = texkit.texture(tex, uv, filter_mode="linear")
    np.testing.assert_allclose(out.reshape(-1, 3), tex.reshape(-1, 3), atol=1e-6)
    # Nearest: floor(u w), floor(v h).
    out = texkit.texture(tex, uv_of([[0.3, 0.9], [0.74, 0.26]]), filter_mode="nearest")
    np.testing.assert_array_equal(out.reshape(-1, 3), [[1, 3, 31], [2, 1, 12]])
    # Midway between texels 1 and 2 along u.
    out = texkit.texture(tex, uv_of([[0.5, 0.125]]), filter_mode="linear")
    np.testing.assert_allclose(out.reshape(3), [1.5, 0, 1.5], atol=1e-6)


def test_boundary_modes():
    tex = grid(4, 4)
    # wrap: the fractional part.
    a = texkit.texture(tex, uv_of([[1.375, 2.125]]), filter_mode="linear", boundary_mode="wrap")
    b = texkit.texture(tex, uv_of([[0.375, 0.125]]), filter_mode="linear")
    np.testing.assert_allclose(a, b, atol=1e-6)
    # clamp: to the centres of the edge texels.
    out = texkit.texture(tex, uv_of([[-3.0, 0.125], [7.0, 0.875]]), filter_mode="linear", boundary_mode="clamp")
    np.testing.assert_allclose(out.reshape(-1, 3), [[0, 0, 0], [3, 3, 33]], atol=1e-6)
    # zero: zeros outside; half a texel out blends the edge with zero.
    out = texkit.texture(tex + 1, uv_of([[-0.5, 0.125], [1.0, 0.125]]), filter_mode="linear", boundary_mode="zero")
    np.testing.assert_allclose(out.reshape(-1, 3)[0], [0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(out.reshape(-1, 3)[1], [0.5 * 4, 0.5 * 1, 0.5 * 4], atol=1e-6)
    out = texkit.texture(tex + 1, uv_of([[1.2, 0.5]]), filter_mode="nearest", boundary_mode="zero")
    np.testing.assert_array_equal(out.reshape(3), [0, 0, 0])


def test_mip_level_from_uv_da():
    rng = np.random.default_rng(0)
    tex = rng.random((1, 16, 16, 4)).astype(np.float32)
    levels = texkit.Texture.from_array(tex[0]).levels()
    uv = uv_of([[0.3, 0.6]])
    at = lambda level, u=0.3, v=0.6: texkit.Texture.from_array(levels[level]).sample(
        np.array([[u, v]]), filter="bilinear"
    )[0]
    # A footprint 4 texels wide: level 2 exactly.
    da = np.array([4 / 16, 0, 0, 4 / 16], np.float32).reshape(1, 1, 1, 4)
    out = texkit.texture(tex, uv, da, filter_mode="linear-mipmap-linear")
    np.testing.assert_allclose(out.reshape(4), at(2), atol=1e-5)
    # 2^2.5 texels: linear blends levels 2 and 3 half and half; nearest-mip
    # takes floor(D) = 2.
    s = 2 ** 2.5 / 16
    da = np.array([s, 0, 0, s], np.float32).reshape(1, 1, 1, 4)
    out = texkit.texture(tex, uv, da, filter_mode="linear-mipmap-linear")
    np.testing.assert_allclose(out.reshape(4), 0.5 * (at(2) + at(3)), atol=1e-5)
    out = texkit.texture(tex, uv, da, filter_mode="linear-mipmap-nearest")
    np.testing.assert_allclose(out.reshape(4), at(2), atol=1e-5)
    # The level follows the footprint's major axis (du/dY here), as nvdiffrast.
    da = np.array([0, 8 / 16, 1 / 16, 0], np.float32).reshape(1, 1, 1, 4)
    out = texkit.texture(tex, uv, da)  # auto: linear-mipmap-linear
    np.testing.assert_allclose(out.reshape(4), at(3), atol=1e-5)
    # max_mip_level caps it; magnification stays on level 0.
    out = texkit.texture(tex, uv, da, max_mip_level=1)
    np.testing.assert_allclose(out.reshape(4), at(1), atol=1e-5)
    da = np.full((1, 1, 1, 4), 1e-4, np.float32)
    np.testing.assert_allclose(texkit.texture(tex, uv, da).reshape(4), at(0), atol=1e-5)


def test_batches_broadcast_and_channels():
    tex = np.random.default_rng(1).random((1, 8, 8, 6)).astype(np.float32)
    uv = np.random.default_rng(2).random((3, 4, 5, 2)).astype(np.float32)
    out = texkit.texture(tex, uv)
    assert out.shape == (3, 4, 5, 6) and out.dtype == np.float32
    # The six channels are those of two lookups of four.
    one = texkit.texture(tex[..., 4:6], uv)
    np.testing.assert_allclose(out[..., 4:6], one, atol=1e-6)


def test_errors():
    tex = grid(4, 4)
    with pytest.raises(errors.UnknownValueError, match="linear-mipmap-linear"):
        texkit.texture(tex, uv_of([[0, 0]]), filter_mode="trilinear")
    with pytest.raises(errors.UnknownValueError, match="wrap, clamp, zero, cube"):
        texkit.texture(tex, uv_of([[0, 0]]), boundary_mode="mirror")
    with pytest.raises(errors.ShapeError, match="needs uv_da"):
        texkit.texture(tex, uv_of([[0, 0]]), filter_mode="linear-mipmap-nearest")
    with pytest.raises(errors.ShapeError, match="uv_da must have shape"):
        texkit.texture(tex, uv_of([[0, 0]]), np.zeros((1, 1, 1, 2)))
    with pytest.raises(ValueError, match="uv must have shape"):
        texkit.texture(tex, np.zeros((1, 2, 3)))


def test_nvdiffrast_positional_order_bias_and_a_prebuilt_mip():
    rng = np.random.default_rng(1)
    tex = rng.random((1, 32, 32, 5)).astype(np.float32)
    uv = rng.random((1, 8, 8, 2)).astype(np.float32)
    da = np.full((1, 8, 8, 4), 2 / 32, np.float32) * [1, 0, 0, 1]
    # nvdiffrast's order: tex, uv, uv_da, mip_level_bias, mip, filter_mode,
    # boundary_mode, max_mip_level (8 positional arguments).
    pos = texkit.texture(tex, uv, da, None, None, "linear-mipmap-linear", "clamp", 3)
    kw = texkit.texture(tex, uv, uv_da=da, filter_mode="linear-mipmap-linear", boundary_mode="clamp", max_mip_level=3)
    np.testing.assert_array_equal(pos, kw)
    # mip= gives the same results as building the pyramid on the call.
    mip = texkit.texture_construct_mip(tex)
    np.testing.assert_array_equal(texkit.texture(tex, uv, da, mip=mip, boundary_mode="clamp"), texkit.texture(tex, uv, da, boundary_mode="clamp"))
    with pytest.raises(errors.ShapeError, match="built for a texture of shape"):
        texkit.texture(tex[:, :16], uv, da, mip=mip)
    # The footprint of 2 texels is level 1; a bias of +1 reads level 2,
    # the bias alone (no uv_da) is the level.
    levels = texkit.Texture.from_array(tex[0, ..., :4]).levels()
    at2 = texkit.Texture.from_array(levels[2]).sample(uv.reshape(-1, 2), filter="bilinear")
    biased = texkit.texture(tex, uv, da, np.ones((1, 8, 8), np.float32), mip=mip)
    np.testing.assert_allclose(biased.reshape(-1, 5)[:, :4], at2, atol=1e-5)
    alone = texkit.texture(tex, uv, mip_level_bias=np.full((1, 8, 8), 2.0, np.float32), mip=mip)
    np.testing.assert_allclose(alone.reshape(-1, 5)[:, :4], at2, atol=1e-5)


def test_linear_reads_the_callers_array_in_place():
    rng = np.random.default_rng(2)
    tex = rng.random((1, 64, 48, 6)).astype(np.float32)
    uv = (rng.random((1, 16, 16, 2)) * 3 - 1).astype(np.float32)
    for mode, filt in (("linear", "bilinear"), ("nearest", "nearest")):
        out = texkit.texture(tex, uv, filter_mode=mode)
        padded = np.concatenate([tex[0], np.zeros((64, 48, 2), np.float32)], axis=-1)
        want = np.concatenate(
            [texkit.Texture.from_array(padded[..., g : g + 4], srgb=False).sample(uv.reshape(-1, 2), filter=filt) for g in (0, 4)],
            axis=1,
        )[:, :6]
        np.testing.assert_allclose(out.reshape(-1, 6), want, atol=4e-6)
    # An in-place update (a training step) is seen on the next call: no cache.
    before = texkit.texture(tex, uv, filter_mode="linear")
    tex *= 0.5
    after = texkit.texture(tex, uv, filter_mode="linear")
    np.testing.assert_allclose(after, before * 0.5, atol=1e-6)
