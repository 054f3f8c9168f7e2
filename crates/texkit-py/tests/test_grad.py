"""texkit.texture_grad against independent computations: central
differences of texkit.texture, the adjoint identity, partition of unity,
thread counts, grid_sample-free checks of shapes and bad input. (The
per-lookup central differences of every filter, EWA's analytic weights
included, are the Rust tests in texture/grad/tests.rs.)"""

import numpy as np
import pytest

import texkit
from texkit import errors

FILTERS = ["nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear", "aniso", "ewa"]


def inputs(seed=0, n=1, h=16, w=16, c=3, lh=6, lw=5):
    rng = np.random.default_rng(seed)
    tex = (0.2 + 0.6 * rng.random((n, h, w, c))).astype(np.float32)
    uv = (rng.random((n, lh, lw, 2)) * 1.6 - 0.3).astype(np.float32)
    ang = rng.random((n, lh, lw, 2)) * 2 * np.pi
    s = 0.5 + 5 * rng.random((n, lh, lw, 2))
    da = np.stack([s[..., 0] * np.cos(ang[..., 0]) / w, s[..., 1] * np.cos(ang[..., 1]) / w,
                   s[..., 0] * np.sin(ang[..., 0]) / h, s[..., 1] * np.sin(ang[..., 1]) / h], -1).astype(np.float32)
    bias = (rng.random((n, lh, lw)) * 2 - 0.5).astype(np.float32)
    dy = (rng.random((n, lh, lw, c)) - 0.4).astype(np.float32)
    return tex, uv, da, bias, dy


def loss(dy, *args, **kw):
    return float((texkit.texture(*args, **kw).astype(np.float64) * dy).sum())


@pytest.mark.parametrize("mode", FILTERS)
@pytest.mark.parametrize("boundary", ["wrap", "clamp", "zero"])
def test_adjoint_identity_and_partition_of_unity(mode, boundary):
    tex, uv, da, bias, dy = inputs(1)
    kw = dict(uv_da=da, mip_level_bias=bias if "mipmap" in mode else None, filter_mode=mode, boundary_mode=boundary)
    g = texkit.texture_grad(tex, uv, dy, **kw)
    assert g.tex.shape == tex.shape
    # Linear in the texels: <dy, f(tex)> = <grad, tex>, the pyramid's
    # adjoint included.
    lhs = loss(dy, tex, uv, da, kw["mip_level_bias"], None, mode, boundary)
    rhs = float((g.tex.astype(np.float64) * tex).sum())
    assert abs(lhs - rhs) < 1e-4 * max(1.0, abs(lhs))
    if boundary == "wrap":
        # Each lookup's weights sum to one.
        np.testing.assert_allclose(g.tex.sum(axis=(0, 1, 2)), dy.sum(axis=(0, 1, 2)), rtol=1e-4)
    assert (g.uv is None) == (mode == "nearest")
    assert (g.uv_da is None) == (mode in ("nearest", "linear"))
    assert (g.mip_level_bias is None) == ("mipmap" not in mode)


def away_from_centres(uv, size, levels):
    """uv moved so that on each of `levels` levels the texel-space position
    is at least 0.15 texel from a texel centre (bilinear's kinks)."""
    out = uv.copy()
    for axis, n in ((0, size[1]), (1, size[0])):
        x = uv[..., axis] * n - 0.5
        out[..., axis] = (np.floor(x) + 0.35 + 0.3 * (x - np.floor(x)) + 0.5) / n
    return out


def test_linear_and_trilinear_match_central_differences():
    tex, uv, da, bias, dy = inputs(2, lh=4, lw=4)
    uv = away_from_centres(uv, (16, 16), 1)
    # Bilinear in uv.
    g = texkit.texture_grad(tex, uv, dy, filter_mode="linear")
    h = 1e-3 / 16
    for idx in np.ndindex(uv.shape):
        up, dn = uv.copy(), uv.copy()
        up[idx] += h
        dn[idx] -= h
        fd = (loss(dy, tex, up, filter_mode="linear") - loss(dy, tex, dn, filter_mode="linear")) / (2 * h)
        assert abs(g.uv[idx] - fd) < 2e-2 * max(1.0, abs(fd)), (idx, g.uv[idx], fd)
    # Trilinear: the bias and the derivatives move the level (isotropic
    # footprints of 2^1.3 texels: level 1.3 + bias).
    iso = np.zeros_like(da)
    iso[..., 0] = iso[..., 3] = 2 ** 1.3 / 16
    bias = np.full(bias.shape, 0.2, np.float32)
    g = texkit.texture_grad(tex, uv, dy, uv_da=iso, mip_level_bias=bias)
    for idx in np.ndindex(bias.shape):
        up, dn = bias.copy(), bias.copy()
        up[idx] += 1e-2
        dn[idx] -= 1e-2
        fd = (loss(dy, tex, uv, iso, up) - loss(dy, tex, uv, iso, dn)) / 2e-2
        assert abs(g.mip_level_bias[idx] - fd) < 2e-2 * max(0.1, abs(fd)), (idx, g.mip_level_bias[idx], fd)
    for idx in list(np.ndindex(iso.shape))[::5]:
        up, dn = iso.copy(), iso.copy()
        step = 1e-2 * 2 ** 1.3 / 16
        up[idx] += step
        dn[idx] -= step
        fd = (loss(dy, tex, uv, up, bias) - loss(dy, tex, uv, dn, bias)) / (2 * step)
        # At an isotropic footprint the major axis' derivative is the mean
        # of the two axes' one-sided ones: compare with the mean here too.
        assert abs(g.uv_da[idx] - fd) < 5e-2 * max(1.0, abs(fd)), (idx, g.uv_da[idx], fd)


@pytest.mark.parametrize("mode", ["linear-mipmap-linear", "aniso"])
def test_directional_derivatives_over_a_batch(mode):
    # Every uv (and uv_da) moved at once in a random direction: kinks of
    # single lookups average out of the sum. Aniso's probe count jumps with
    # uv_da (a step, which no difference quotient survives): its uv_da
    # gradient is checked per lookup away from the jumps in the Rust tests.
    tex, uv, da, bias, dy = inputs(3, lh=30, lw=30)
    rng = np.random.default_rng(4)
    g = texkit.texture_grad(tex, uv, dy, uv_da=da, filter_mode=mode)
    for name in ("uv",) if mode == "aniso" else ("uv", "uv_da"):
        base = uv if name == "uv" else da
        d = rng.standard_normal(base.shape).astype(np.float32) * (2e-3 / 16 if name == "uv" else 2e-3 * np.abs(da).mean())
        args = lambda s: (tex, uv + s * d, da) if name == "uv" else (tex, uv, da + s * d)  # noqa: E731
        fd = (loss(dy, *args(1), filter_mode=mode) - loss(dy, *args(-1), filter_mode=mode)) / 2
        got = float((getattr(g, name).astype(np.float64) * d).sum())
        assert abs(got - fd) < 0.05 * abs(fd), (name, got, fd)


def test_gradients_are_the_same_bits_on_1_2_and_4_threads():
    tex, uv, da, bias, dy = inputs(5, h=64, w=64, lh=200, lw=200)
    for mode in ("linear", "linear-mipmap-linear", "ewa"):
        runs = [texkit.texture_grad(tex, uv, dy, uv_da=da, filter_mode=mode, threads=t) for t in (1, 2, 4)]
        for r in runs[1:]:
            for a, b in zip(runs[0], r):
                if a is not None:
                    np.testing.assert_array_equal(a, b)


def test_mip_forms_broadcasting_and_channels():
    tex, uv, da, bias, dy = inputs(6, n=2, c=5)
    # A prebuilt pyramid: the same gradients as building it on the call.
    a = texkit.texture_grad(tex, uv, dy, uv_da=da)
    b = texkit.texture_grad(tex, uv, dy, uv_da=da, mip=texkit.texture_construct_mip(tex))
    np.testing.assert_array_equal(a.tex, b.tex)
    # A list of levels: one gradient a level, level 0's on tex; pushed
    # through the pyramid's adjoint they give the base texture's.
    levels = [texkit._native.build_pyramid(np.ascontiguousarray(t)) for t in tex]
    mip = [np.stack([lv[k] for lv in levels]) for k in range(1, len(levels[0]))]
    c = texkit.texture_grad(tex, uv, dy, uv_da=da, mip=mip)
    assert [m.shape for m in c.mip] == [m.shape for m in mip]
    np.testing.assert_allclose(texkit.texture(tex, uv, da, mip=mip), texkit.texture(tex, uv, da), atol=1e-6)
    for bi in range(2):
        back = texkit._native.pyramid_adjoint(levels[bi], [c.tex[bi]] + [m[bi] for m in c.mip])
        np.testing.assert_allclose(back, a.tex[bi], atol=1e-5)
    # A texture of minibatch 1 shared by two uv batches: summed gradients.
    one = texkit.texture_grad(tex[:1], uv, dy, uv_da=da)
    parts = [texkit.texture_grad(tex[:1], uv[i : i + 1], dy[i : i + 1], uv_da=da[i : i + 1]).tex for i in range(2)]
    np.testing.assert_allclose(one.tex, parts[0] + parts[1], atol=1e-6)
    # [H, W, C] in, [H, W, C] out.
    assert texkit.texture_grad(tex[0], uv, dy, filter_mode="linear").tex.shape == tex.shape[1:]


def test_bad_input():
    tex, uv, da, bias, dy = inputs(7)
    with pytest.raises(errors.ShapeError, match=r"dy must have the output's shape \(1, 6, 5, 3\); got \(1, 6, 5, 2\)"):
        texkit.texture_grad(tex, uv, dy[..., :2])
    with pytest.raises(errors.UnknownValueError, match="has no gradient; expected one of: auto, nearest"):
        texkit.texture_grad(tex, uv, dy, uv_da=da, filter_mode="sat")
    with pytest.raises(errors.ShapeError, match="half the level below"):
        texkit.texture_grad(tex, uv, dy, uv_da=da, mip=[np.zeros((1, 7, 8, 3), np.float32)])
    # NaN and infinite uv: zero gradients there, finite elsewhere.
    bad = uv.copy()
    bad[0, 0, 0] = [np.nan, 0.5]
    bad[0, 0, 1] = [np.inf, -np.inf]
    for mode in FILTERS:
        g = texkit.texture_grad(tex, bad, dy, uv_da=da, filter_mode=mode)
        assert np.isfinite(g.tex).all()
        if g.uv is not None:
            assert (g.uv[0, 0, :2] == 0).all() and np.isfinite(g.uv).all()
    # Empty lookups: empty gradients.
    e = texkit.texture_grad(tex, uv[:, :0], dy[:, :0], uv_da=da[:, :0], filter_mode="ewa")
    assert e.uv.shape == (1, 0, 5, 2) and not e.tex.any()


def cube_inputs(seed=8, n=8, c=3, lh=10, lw=12):
    rng = np.random.default_rng(seed)
    tex = (0.2 + 0.6 * rng.random((1, 6, n, n, c))).astype(np.float32)
    d = rng.standard_normal((1, lh, lw, 3)).astype(np.float32)
    da = (rng.standard_normal((1, lh, lw, 6)) * 2.0 / n).astype(np.float32)
    bias = (rng.random((1, lh, lw)) * 2 - 0.5).astype(np.float32)
    dy = (rng.random((1, lh, lw, c)) - 0.4).astype(np.float32)
    return tex, d, da, bias, dy


@pytest.mark.parametrize("mode", ["nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear"])
def test_cube_maps(mode):
    tex, d, da, bias, dy = cube_inputs()
    kw = dict(uv_da=da, mip_level_bias=bias if "mipmap" in mode else None, filter_mode=mode, boundary_mode="cube")
    g = texkit.texture_grad(tex, d, dy, **kw)
    assert g.tex.shape == tex.shape
    # The transpose (the faces' pyramids and the corner rule included) and
    # partition of unity.
    lhs = loss(dy, tex, d, da, kw["mip_level_bias"], None, mode, "cube")
    assert abs(lhs - float((g.tex.astype(np.float64) * tex).sum())) < 1e-4 * max(1.0, abs(lhs))
    np.testing.assert_allclose(g.tex.sum(axis=(0, 1, 2, 3)), dy.sum(axis=(0, 1, 2)), rtol=1e-4)
    if mode == "nearest":
        assert g.uv is None
        return
    assert g.uv.shape == d.shape and (g.uv_da is not None) == ("mipmap" in mode)
    # Directions moved at once in a random direction, against the forward
    # pass (kinks of single lookups average out).
    rng = np.random.default_rng(9)
    step = rng.standard_normal(d.shape).astype(np.float32) * 2e-4
    fd = (loss(dy, tex, d + step, da, kw["mip_level_bias"], None, mode, "cube")
          - loss(dy, tex, d - step, da, kw["mip_level_bias"], None, mode, "cube")) / 2
    got = float((g.uv.astype(np.float64) * step).sum())
    assert abs(got - fd) < 0.05 * abs(fd) + 1e-6, (got, fd)


@pytest.mark.parametrize("mode", FILTERS)
@pytest.mark.parametrize("boundary", ["wrap", "clamp", "zero"])
def test_the_differentiated_function_is_texture(mode, boundary):
    # _native.texture_taps sums the adjoint's taps: the function whose
    # gradient texture_grad gives. It is texkit.texture's forward pass.
    tex, uv, da, bias, dy = inputs(10)
    kinds = dict(zip(FILTERS, ["nearest", "bilinear", "mip-nearest", "mip-linear", "aniso", "ewa"]))
    wraps = {"wrap": "repeat", "clamp": "clamp", "zero": "border"}
    b = bias if "mipmap" in mode else None
    levels = texkit._native.build_pyramid(tex[0])
    cap = len(levels) - 1 if "mipmap" in mode else None
    got = texkit._native.texture_taps(
        levels, uv.reshape(-1, 2), da.reshape(-1, 4), None if b is None else b.reshape(-1), kinds[mode], wraps[boundary], cap
    )
    want = texkit.texture(tex, uv, da, b, filter_mode=mode, boundary_mode=boundary).reshape(-1, 3)
    np.testing.assert_allclose(got, want, atol=2e-5)
