"""texkit.texture against a numpy reference of nvdiffrast's forward texture
kernel (``TextureFwdKernelTemplate`` in nvdiffrast's texture.cu), written
from its definitions here: 2D textures in every filter and boundary mode
with anisotropic uv_da, per-pixel bias and max_mip_level, and cube maps
with seamless edges and nvdiffrast's corner rule.
"""

import numpy as np
import pytest

import texkit


def pyramid(tex):
    """nvdiffrast's mip chain: 2 x 2 box averages (1 x 2 on a side of 1)."""
    levels = [tex]
    while max(levels[-1].shape[:2]) > 1:
        a = levels[-1]
        if a.shape[0] == 1:
            a = 0.5 * (a[:, 0::2] + a[:, 1::2])
        elif a.shape[1] == 1:
            a = 0.5 * (a[0::2] + a[1::2])
        else:
            a = 0.25 * (a[0::2, 0::2] + a[0::2, 1::2] + a[1::2, 0::2] + a[1::2, 1::2])
        levels.append(a)
    return levels


def lerp(a, b, t):
    return a + t[:, None] * (b - a)


def bilinear_2d(level, u, v, boundary):
    h, w = level.shape[:2]
    if boundary == "wrap":
        u, v = u - np.floor(u), v - np.floor(v)
    x, y = u * w - 0.5, v * h - 0.5
    still_x = np.zeros_like(x, bool)
    still_y = np.zeros_like(y, bool)
    if boundary == "clamp":
        x, y = np.clip(x, 0, w - 1), np.clip(y, 0, h - 1)
        still_x, still_y = (x == 0) | (x == w - 1), (y == 0) | (y == h - 1)
    i0, j0 = np.floor(x).astype(int), np.floor(y).astype(int)
    i1, j1 = i0 + ~still_x, j0 + ~still_y
    fx, fy = x - i0, y - j0

    def at(i, j):
        if boundary == "wrap":
            return level[j % h, i % w]
        inside = (i >= 0) & (i < w) & (j >= 0) & (j < h)
        return np.where(inside[:, None], level[np.clip(j, 0, h - 1), np.clip(i, 0, w - 1)], 0.0)

    return lerp(lerp(at(i0, j0), at(i1, j0), fx), lerp(at(i0, j1), at(i1, j1), fx), fy)


def mip_level(ds, dt, n_u, n_v, bias, top):
    """(dsdx, dsdy), (dtdx, dtdy) per lookup: nvdiffrast's calculateMipLevel."""
    dsdx, dsdy = ds[:, 0] * n_u, ds[:, 1] * n_u
    dtdx, dtdy = dt[:, 0] * n_v, dt[:, 1] * n_v
    a = dsdx * dsdx + dtdx * dtdx
    b = dsdy * dsdy + dtdy * dtdy
    c = dsdx * dsdy + dtdx * dtdy
    major = 0.5 * (a + b) + np.sqrt(0.25 * (a - b) ** 2 + c * c)
    with np.errstate(divide="ignore"):
        level = 0.5 * np.log2(major)
    if bias is not None:
        level = level + bias
    return np.clip(np.nan_to_num(level, nan=0.0), 0.0, top)


def blend_levels(levels, level, mode, sample):
    """linear-mipmap-nearest: level floor(D); linear-mipmap-linear: the two
    levels around D blended by its fraction."""
    k0 = np.floor(level).astype(int)
    out = np.stack([sample(levels[k], i) for i, k in enumerate(k0)])
    if mode == "linear-mipmap-linear":
        k1 = np.minimum(k0 + 1, len(levels) - 1)
        nxt = np.stack([sample(levels[k], i) for i, k in enumerate(k1)])
        out = lerp(out, nxt, level - k0)
    return out


def reference_2d(tex, uv, da, bias, mode, boundary, max_level=None):
    h, w = tex.shape[:2]
    u, v = uv[:, 0].astype(np.float64), uv[:, 1].astype(np.float64)
    t64 = tex.astype(np.float64)
    if mode == "nearest":
        if boundary == "wrap":
            u, v = u - np.floor(u), v - np.floor(v)
        i, j = np.floor(u * w).astype(int), np.floor(v * h).astype(int)
        inside = (i >= 0) & (i < w) & (j >= 0) & (j < h)
        got = t64[np.clip(j, 0, h - 1), np.clip(i, 0, w - 1)]
        return np.where(inside[:, None] | (boundary != "zero"), got, 0.0)
    if mode == "linear":
        return bilinear_2d(t64, u, v, boundary)
    levels = pyramid(t64)
    top = len(levels) - 1 if max_level is None else min(max_level, len(levels) - 1)
    level = mip_level(da[:, 0:2], da[:, 2:4], w, h, bias, top)
    return blend_levels(levels, level, mode, lambda lv, i: bilinear_2d(lv, u[i : i + 1], v[i : i + 1], boundary)[0])


@pytest.mark.parametrize("boundary", ["wrap", "clamp", "zero"])
@pytest.mark.parametrize("mode", ["nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear"])
def test_2d_matches_the_reference(mode, boundary):
    rng = np.random.default_rng(7)
    tex = rng.random((32, 64, 4), dtype=np.float32)
    n = 600
    uv = (rng.random((n, 2)) * 1.6 - 0.3).astype(np.float32)
    # Anisotropic Jacobians: footprints from a tenth of a texel to 40 texels.
    scale = np.exp(rng.uniform(np.log(0.1), np.log(40), (n, 1))) / 64
    da = (rng.normal(size=(n, 4)) * scale).astype(np.float32)
    bias = rng.uniform(-1, 1, n).astype(np.float32)
    for b, cap in ((None, None), (bias, None), (None, 3)):
        args = dict(filter_mode=mode, boundary_mode=boundary, max_mip_level=cap)
        uvda = da.reshape(1, 1, n, 4) if "mipmap" in mode else None
        got = texkit.texture(tex[None], uv.reshape(1, 1, n, 2), uvda, None if b is None else b.reshape(1, 1, n), **args)
        want = reference_2d(tex, uv, da, b, mode, boundary, cap)
        err = np.abs(got.reshape(n, 4) - want).max()
        assert err < 2e-5, f"{mode} {boundary} bias={b is not None} cap={cap}: {err}"
        # The prebuilt pyramid gives the same results.
        if "mipmap" in mode:
            mip = texkit.texture_construct_mip(tex[None])
            again = texkit.texture(tex[None], uv.reshape(1, 1, n, 2), uvda, None if b is None else b.reshape(1, 1, n), mip=mip, **args)
            np.testing.assert_array_equal(again, got)


# Cube maps. OpenGL's table: the face of a direction is its major axis
# (ties to x, then y), and (sc, tc, ma) on it are linear in the direction.
TABLE = np.array(
    [
        [[0, 0, -1], [0, -1, 0], [1, 0, 0]],  # +x: sc = -z, tc = -y, ma = x
        [[0, 0, 1], [0, -1, 0], [-1, 0, 0]],  # -x
        [[1, 0, 0], [0, 0, 1], [0, 1, 0]],  # +y
        [[1, 0, 0], [0, 0, -1], [0, -1, 0]],  # -y
        [[1, 0, 0], [0, -1, 0], [0, 0, 1]],  # +z
        [[-1, 0, 0], [0, -1, 0], [0, 0, -1]],  # -z
    ],
    float,
)


def face_of(d):
    a = np.abs(d)
    return np.where(
        (a[:, 2] > np.maximum(a[:, 0], a[:, 1])),
        4 + (d[:, 2] < 0),
        np.where(a[:, 1] > a[:, 0], 2 + (d[:, 1] < 0), (d[:, 0] < 0).astype(int)),
    )


def face_st(d):
    f = face_of(d)
    sc, tc, ma = np.einsum("nij,nj->in", TABLE[f], d)
    return f, np.clip(0.5 * sc / ma + 0.5, 0, 1), np.clip(0.5 * tc / ma + 0.5, 0, 1)


def plane_direction(face, s, t):
    """The point (s, t) of a face's plane, extended past its edges: the
    inverse of the table (its rows are orthonormal)."""
    return TABLE[face].T @ np.array([2 * s - 1, 2 * t - 1, 1.0])


def cube_texel(level, face, i, j):
    """Texel (i, j) of a face, where one of i, j may be one past an edge:
    the texel of the neighbouring face that the texel centre's direction
    points at. None for a corner (both past)."""
    n = level.shape[1]
    if 0 <= i < n and 0 <= j < n:
        return level[face, j, i]
    if not (0 <= i < n or 0 <= j < n):
        return None
    d = plane_direction(face, (i + 0.5) / n, (j + 0.5) / n)[None]
    f, s, t = face_st(d)
    return level[f[0], min(int(t[0] * n), n - 1), min(int(s[0] * n), n - 1)]


def cube_bilinear(level, face, s, t):
    n = level.shape[1]
    x, y = s * n - 0.5, t * n - 0.5
    i, j = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - i, y - j
    quad = [cube_texel(level, face, i + a, j + b) for b in (0, 1) for a in (0, 1)]
    if any(q is None for q in quad):
        mean = sum(q for q in quad if q is not None) / 3
        quad = [mean if q is None else q for q in quad]
    top = quad[0] + fx * (quad[1] - quad[0])
    bottom = quad[2] + fx * (quad[3] - quad[2])
    return top + fy * (bottom - top)


def reference_cube(faces, dirs, da, mode):
    n = faces.shape[1]
    f, s, t = face_st(dirs)
    if mode == "nearest":
        return faces[f, np.minimum((t * n).astype(int), n - 1), np.minimum((s * n).astype(int), n - 1)]
    levels = [np.stack(p) for p in zip(*[pyramid(faces[k]) for k in range(6)])]
    if mode == "linear":
        return np.stack([cube_bilinear(levels[0], f[i], s[i], t[i]) for i in range(len(dirs))])
    # d(s, t)/d(X, Y): s = (sc / ma + 1) / 2 with sc, ma linear in the
    # direction, so ds = (dsc ma - sc dma) / (2 ma^2).
    m = TABLE[f]
    sc, tc, ma = np.einsum("nij,nj->in", m, dirs)
    dX = np.einsum("nij,nj->in", m, da[:, 0::2])
    dY = np.einsum("nij,nj->in", m, da[:, 1::2])
    ds = np.stack([(dX[0] * ma - sc * dX[2]), (dY[0] * ma - sc * dY[2])], 1) / (2 * ma * ma)[:, None]
    dt = np.stack([(dX[1] * ma - tc * dX[2]), (dY[1] * ma - tc * dY[2])], 1) / (2 * ma * ma)[:, None]
    level = mip_level(ds, dt, n, n, None, len(levels) - 1)
    return blend_levels(levels, level, mode, lambda lv, i: cube_bilinear(lv, f[i], s[i], t[i]))


@pytest.mark.parametrize("mode", ["nearest", "linear", "linear-mipmap-nearest", "linear-mipmap-linear"])
def test_cube_matches_the_reference(mode):
    rng = np.random.default_rng(11)
    faces = rng.random((6, 8, 8, 3), dtype=np.float32)
    # Random directions, and directions on edges and at the eight corners.
    dirs = rng.normal(size=(300, 3))
    edge = rng.uniform(-1, 1, (60, 3))
    axes = rng.integers(0, 3, (60, 2))
    for k, (p, q) in enumerate(axes):
        edge[k, p] = np.sign(edge[k, p]) or 1.0
        edge[k, (p + 1 + q % 2) % 3] = np.sign(edge[k, (p + 1 + q % 2) % 3]) or 1.0
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float) * [1, 0.999, 0.998]
    dirs = np.concatenate([dirs, edge * 3.0, corners]).astype(np.float32)
    da = (rng.normal(size=(len(dirs), 6)) * np.exp(rng.uniform(-5, 0, (len(dirs), 1)))).astype(np.float32)
    uvda = da.reshape(1, 1, -1, 6) if "mipmap" in mode else None
    got = texkit.texture(faces[None], dirs.reshape(1, 1, -1, 3), uvda, filter_mode=mode, boundary_mode="cube")
    want = reference_cube(faces.astype(np.float64), dirs.astype(np.float64), da.astype(np.float64), mode)
    err = np.abs(got.reshape(-1, 3) - want).max()
    assert err < 5e-5, f"{mode}: {err}"
    # A prebuilt cube pyramid: the same results.
    mip = texkit.texture_construct_mip(faces[None], cube_mode=True)
    again = texkit.texture(faces[None], dirs.reshape(1, 1, -1, 3), uvda, mip=mip, filter_mode=mode, boundary_mode="cube")
    np.testing.assert_array_equal(again, got)


def test_cube_errors():
    from texkit import errors

    faces = np.zeros((1, 6, 4, 4, 3), np.float32)
    d = np.ones((1, 1, 1, 3), np.float32)
    with pytest.raises(errors.ShapeError, match=r"\[minibatch, 6, N, N, C\]"):
        texkit.texture(np.zeros((1, 6, 4, 5, 3), np.float32), d, boundary_mode="cube")
    with pytest.raises(errors.ShapeError, match=r"uv must have shape \[minibatch, h, w, 3\]"):
        texkit.texture(faces, d[..., :2], boundary_mode="cube")
    with pytest.raises(errors.UnknownValueError, match="no cube map form"):
        texkit.texture(faces, d, np.zeros((1, 1, 1, 6), np.float32), filter_mode="ewa", boundary_mode="cube")
    with pytest.raises(errors.ShapeError, match="cube_mode=False"):
        texkit.texture(faces, d, mip=texkit.texture_construct_mip(faces[0, 0]), boundary_mode="cube")
    # Zero and NaN directions read zeros, as nvdiffrast's invalid uv.
    bad = np.array([0, 0, 0, np.nan, 1, 0], np.float32).reshape(1, 1, 2, 3)
    np.testing.assert_array_equal(texkit.texture(faces + 1, bad, boundary_mode="cube"), 0)
