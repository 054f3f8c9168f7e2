"""Texture, its lookups against the CLI, shapes, dtypes and errors."""

import json
import os
import subprocess
import sys
import tempfile
import threading

import numpy as np
import pytest

import texkit
from texkit import errors

FILTERS = ["nearest", "bilinear", "trilinear", "aniso", "ewa", "sat", "convolve"]
WRAPS = ["repeat", "clamp", "mirror", "border"]


@pytest.fixture(scope="module")
def png(tmp_path_factory):
    rng = np.random.default_rng(7)
    a = rng.integers(0, 256, size=(32, 48, 4), dtype=np.uint8)
    a[..., 3] = 255
    path = tmp_path_factory.mktemp("tex") / "t.png"
    _write_png(path, a)
    return path, a


def _write_png(path, a):
    # Through texkit itself: a float texture's level 0 saved by the CLI
    # would need the CLI; write the PNG by hand (zlib, no filter).
    import struct
    import zlib

    h, w, _ = a.shape
    raw = b"".join(b"\x00" + a[y].tobytes() for y in range(h))

    def chunk(t, d):
        c = struct.pack(">I", len(d)) + t + d
        return c + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
    data += chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    path.write_bytes(data)


def _lookups(n=200, seed=3):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-0.3, 1.3, size=(n, 2)).astype(np.float32)
    s = (2.0 ** rng.uniform(-2, 4, size=n) / 48).astype(np.float32)
    a = rng.uniform(0, np.pi, size=n).astype(np.float32)
    dx = np.stack([np.cos(a) * s, np.sin(a) * s], -1).astype(np.float32)
    dy = np.stack([-np.sin(a) * s * 0.3, np.cos(a) * s * 0.3], -1).astype(np.float32)
    return uv, dx, dy


@pytest.mark.parametrize("filter", FILTERS)
@pytest.mark.parametrize("wrap", WRAPS)
def test_sample_equals_the_cli(png, tmp_path, texkit_bin, filter, wrap):
    path, _ = png
    uv, dx, dy = _lookups()
    rows = np.concatenate([uv, dx, dy], 1)
    csv = tmp_path / "in.csv"
    csv.write_text("u,v,dudx,dvdx,dudy,dvdy\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in rows) + "\n")
    out = tmp_path / "out.csv"
    subprocess.run(
        [texkit_bin, "sample", str(path), "--input", str(csv), "--output", str(out), "--filter", filter, "--wrap", wrap],
        check=True,
        capture_output=True,
    )
    want = np.loadtxt(out, delimiter=",", skiprows=1, dtype=np.float64)
    tex = texkit.Texture.load(path)
    got = tex.sample(uv, dx, dy, filter=filter, wrap=wrap)
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-6)


def test_shapes_dtypes_and_channels():
    rng = np.random.default_rng(1)
    for shape in [(8, 8), (8, 8, 1), (8, 8, 2), (8, 8, 3), (8, 8, 4)]:
        for dtype in [np.uint8, np.float32, np.float64]:
            a = rng.random(shape)
            a = (a * 255).astype(np.uint8) if dtype == np.uint8 else a.astype(dtype)
            t = texkit.Texture.from_array(a)
            assert (t.width, t.height) == (8, 8)
            assert [l.shape for l in t.levels()] == [(8, 8, 4), (4, 4, 4), (2, 2, 4), (1, 1, 4)]
    t = texkit.Texture.from_array(rng.random((16, 16, 3)).astype(np.float32))
    uv = rng.random((3, 5, 2))
    out = t.sample(uv, filter="bilinear")
    assert out.shape == (3, 5, 4) and out.dtype == np.float32
    # Texel centres give texels exactly (float textures are kept as f32).
    a = rng.random((4, 4, 4)).astype(np.float32)
    t = texkit.Texture.from_array(a)
    centres = np.array([[(i + 0.5) / 4, (j + 0.5) / 4] for j in range(4) for i in range(4)])
    np.testing.assert_array_equal(t.sample(centres, filter="bilinear"), a.reshape(-1, 4))
    # uint8 is sRGB-decoded by default, linear on request.
    g = np.full((2, 2, 1), 188, np.uint8)
    assert abs(texkit.Texture.from_array(g).levels()[0][0, 0, 0] - 0.5029) < 1e-3
    assert abs(texkit.Texture.from_array(g, srgb=False).levels()[0][0, 0, 0] - 188 / 255) < 1e-3


def test_errors_have_classes_and_say_what_is_valid(tmp_path):
    t = texkit.Texture.from_array(np.zeros((4, 4, 3), np.float32))
    with pytest.raises(ValueError, match=r"uv must have shape \(\.\.\., 2\); got \(5, 3\)"):
        t.sample(np.zeros((5, 3)))
    with pytest.raises(errors.ShapeError, match=r"duv_dx must have shape \(5, 2\)"):
        t.sample(np.zeros((5, 2)), np.zeros((4, 2)))
    with pytest.raises(errors.UnknownValueError, match="expected one of: nearest, bilinear"):
        t.sample(np.zeros((1, 2)), filter="bilinar")
    with pytest.raises(errors.UnknownValueError, match="repeat, clamp, mirror, border"):
        t.sample(np.zeros((1, 2)), wrap="tile")
    with pytest.raises(FileNotFoundError):
        texkit.Texture.load(tmp_path / "missing.png")
    with pytest.raises(errors.TexkitFileNotFoundError):
        texkit.Texture.load(tmp_path / "missing.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    with pytest.raises(errors.ImageError):
        texkit.Texture.load(bad)
    with pytest.raises(errors.ShapeError, match="C of 1 to 4"):
        texkit.Texture.from_array(np.zeros((4, 4, 5), np.float32))
    with pytest.raises(errors.ShapeError):
        texkit.Texture.from_array(np.zeros((0, 4, 3), np.float32))
    with pytest.raises(errors.InvalidArgumentError, match="NaN or infinite"):
        texkit.Texture.from_array(np.full((2, 2, 3), np.nan, np.float32))
    # An array handed to the constructor: pointed at from_array, not kept.
    with pytest.raises(errors.InvalidArgumentError, match=r"Texture.from_array\(a\)"):
        texkit.Texture(np.zeros((4, 4, 3), np.float32))
    # NaN coordinates are defined: the border colour.
    out = t.sample(np.array([[np.nan, 0.5]]), border=(1, 0, 0, 1))
    np.testing.assert_array_equal(out, [[1, 0, 0, 1]])
    assert issubclass(errors.TexkitError, Exception)
    assert isinstance(errors.SceneError("x"), ValueError)


def test_threads_sample_at_once():
    rng = np.random.default_rng(5)
    t = texkit.Texture.from_array(rng.random((256, 256, 4)).astype(np.float32))
    uv, dx, dy = _lookups(20000, seed=9)
    want = t.sample(uv, dx, dy, filter="aniso")
    results = [None] * 6

    def work(k):
        results[k] = t.sample(uv, dx, dy, filter="aniso")

    threads = [threading.Thread(target=work, args=(k,)) for k in range(6)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for r in results:
        np.testing.assert_array_equal(r, want)


def test_summed_area_table_means():
    rng = np.random.default_rng(2)
    a = rng.random((16, 24, 4)).astype(np.float32)
    sat = texkit.SummedAreaTable(a)
    boxes = np.array([[0, 0, 24, 16], [3, 2, 9, 7], [5, 5, 6, 6]], np.float64)
    got = sat.box_mean(boxes)
    want = [a[0:16, 0:24].mean((0, 1)), a[2:7, 3:9].mean((0, 1)), a[5, 5]]
    np.testing.assert_allclose(got, want, atol=1e-5)


def test_sample_writes_into_out_and_checks_it():
    tex = texkit.Texture.from_array(np.arange(64, dtype=np.uint8).reshape(4, 4, 4), srgb=False)
    rng = np.random.default_rng(3)
    uv = rng.random((5, 7, 2), dtype=np.float32)
    want = tex.sample(uv, filter="bilinear")
    out = np.full((5, 7, 4), np.nan, np.float32)
    got = tex.sample(uv, filter="bilinear", out=out)
    assert got is out
    np.testing.assert_array_equal(out, want)
    for bad in (np.zeros((5, 7, 4), np.float64), np.zeros((35, 4), np.float32),
                np.zeros((5, 7, 8), np.float32)[..., ::2], [[0.0] * 4] * 35):
        with pytest.raises(errors.ShapeError, match="out must be"):
            tex.sample(uv, filter="bilinear", out=bad)
    # No lookups: an empty result, no panic.
    assert tex.sample(np.zeros((0, 2), np.float32), filter="bilinear").shape == (0, 4)


def test_eight_bit_results_are_the_float_results_rounded_in_the_texture_encoding():
    rng = np.random.default_rng(8)
    pixels = rng.integers(0, 256, (32, 48, 4), dtype=np.uint8)
    uv = rng.random((3000, 2), dtype=np.float32) * 1.5 - 0.25
    d = (rng.random((3000, 2), dtype=np.float32) * 0.05).astype(np.float32)
    for srgb in (False, True):
        tex = texkit.Texture.from_array(pixels, srgb=srgb)
        for filt in ("nearest", "bilinear", "trilinear", "ewa"):
            f = tex.sample(uv, d, d[::-1].copy(), filter=filt)
            got = tex.sample(uv, d, d[::-1].copy(), filter=filt, dtype="uint8")
            assert got.dtype == np.uint8 and got.shape == (3000, 4)
            out = np.zeros((3000, 4), np.uint8)
            assert tex.sample(uv, d, d[::-1].copy(), filter=filt, out=out) is out
            np.testing.assert_array_equal(out, got)
            colour = f[:, :3]
            if srgb:
                colour = np.where(colour <= 0.0031308, 12.92 * colour, 1.055 * np.power(colour, 1 / 2.4) - 0.055)
            want = np.rint(np.clip(np.concatenate([colour, f[:, 3:]], 1), 0, 1) * 255).astype(np.int32)
            diff = np.abs(got.astype(np.int32) - want)
            # Bilinear on linear 8-bit texels runs in fixed point: within 1 LSB.
            fixed = not srgb and filt == "bilinear"
            assert diff.max() <= 1 and (fixed or (diff == 0).mean() > 0.999), (srgb, filt)
    # Nearest on a linear texture gives back the texels themselves.
    tex = texkit.Texture.from_array(pixels, srgb=False)
    centres = np.stack(np.meshgrid((np.arange(48) + 0.5) / 48, (np.arange(32) + 0.5) / 32), -1).astype(np.float32)
    np.testing.assert_array_equal(tex.sample(centres, filter="nearest", dtype="uint8"), pixels)
    with pytest.raises(errors.InvalidArgumentError, match="expected one of: float32, uint8"):
        tex.sample(uv, dtype="int16")
    with pytest.raises(errors.ShapeError, match="give one of them"):
        tex.sample(uv, dtype="uint8", out=np.zeros((3000, 4), np.float32))


def test_build_info_names_the_lookup_path():
    info = texkit.build_info()
    assert info["version"] == texkit.__version__
    assert info["simd"] in ("avx2+fma", "portable (CPU without AVX2 and FMA)",
                            "portable (no SIMD form for this CPU)", "portable (TEXKIT_SIMD=off)")
    assert info["threads"] >= 1
    code = "import texkit, json; print(json.dumps(texkit.build_info()))"
    env = dict(os.environ, TEXKIT_SIMD="off")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["simd"] == "portable (TEXKIT_SIMD=off)"
    env["TEXKIT_SIMD"] = "fast"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode != 0 and "expected one of: auto, off" in out.stderr


def test_both_lookup_paths_agree_from_python():
    """The same lookups in a process on the portable path (TEXKIT_SIMD=off)."""
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (33, 17, 4), dtype=np.uint8)
    uv = rng.random((500, 2), dtype=np.float32) * 4 - 2
    d = (rng.random((500, 2), dtype=np.float32) - 0.5) * 0.2
    tex = texkit.Texture.from_array(img)
    code = (
        "import sys, numpy as np, texkit\n"
        "a = np.load(sys.argv[1]); tex = texkit.Texture.from_array(a['img'])\n"
        "np.save(sys.argv[2], np.stack([tex.sample(a['uv'], a['d'], a['d'][:, ::-1], filter=f)"
        " for f in texkit.FILTERS]))\n"
    )
    with tempfile.TemporaryDirectory() as tmp:
        inp, res = os.path.join(tmp, "in.npz"), os.path.join(tmp, "out.npy")
        np.savez(inp, img=img, uv=uv, d=d)
        env = dict(os.environ, TEXKIT_SIMD="off")
        subprocess.run([sys.executable, "-c", code, inp, res], env=env, check=True)
        portable = np.load(res)
    for f, want in zip(texkit.FILTERS, portable):
        got = tex.sample(uv, d, d[:, ::-1], filter=f)
        tol = 1e-4 if f == "aniso" else 2e-6
        np.testing.assert_allclose(got, want, atol=tol, rtol=0, err_msg=f)
