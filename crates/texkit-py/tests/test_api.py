"""render, compare, noise, solid textures and environment maps."""

import os
import numpy as np
import pytest

import texkit
from texkit import envmap, errors, noise

SCENE = {
    "output": {"width": 32, "height": 24, "background": [0, 0, 1]},
    "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0]},
    "textures": [{"name": "c", "pattern": "checker", "size": 64}],
    "materials": [{"name": "m", "base_color": "c"}],
    "objects": [{"type": "quad", "material": "m", "positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]}],
}


def test_render_a_dict_and_a_file(tmp_path):
    img = texkit.render(SCENE)
    assert img.shape == (24, 32, 4) and img.dtype == np.float32
    np.testing.assert_allclose(img[0, 0], [0, 0, 1, 1])  # background
    uv = texkit.render(SCENE, aov="uv", width=16, height=16)
    assert uv.shape == (16, 16, 4) and 0 < uv[8, 8, 0] < 1
    path = tmp_path / "s.toml"
    from texkit._toml import dumps

    path.write_text(dumps(SCENE))
    np.testing.assert_array_equal(texkit.render(path), img)
    with pytest.raises(errors.SceneError, match="camera"):
        texkit.render({"output": {"width": 8}})
    with pytest.raises(errors.TexkitFileNotFoundError):
        texkit.render(tmp_path / "missing.toml")
    with pytest.raises(errors.UnknownValueError, match="color, uv, depth, normal"):
        texkit.render(SCENE, aov="albedo")


def test_render_with_quad_derivatives():
    # A ground plane filling the view: derivatives change across every quad.
    ground = [[-50, 0, 5], [50, 0, 5], [50, 0, -100], [-50, 0, -100]]
    tilted = dict(
        SCENE,
        camera={"position": [0, 1, 0], "look_at": [0, 0, -1.5]},
        objects=[{"type": "quad", "material": "m", "positions": ground}],
    )
    exact = texkit.render(tilted, aov="uv_da", width=16, height=16)
    quad = texkit.render(tilted, aov="uv_da", width=16, height=16, derivatives="quad")
    # One pair for each 2 x 2 quad: the four pixels hold the same values.
    blocks = quad.reshape(8, 2, 8, 2, 4)
    np.testing.assert_array_equal(blocks, np.broadcast_to(blocks[:, :1, :, :1], blocks.shape))
    assert np.abs(exact - quad).max() > 1e-4
    np.testing.assert_array_equal(texkit.render(tilted, aov="uv_da", width=16, height=16, derivatives="exact"), exact)
    with pytest.raises(errors.UnknownValueError, match="exact, quad"):
        texkit.render(tilted, derivatives="fine")


def test_compare_rows():
    rows = texkit.compare(SCENE, filters=["nearest", "ewa"], reference_spp=2)
    assert [r["filter"] for r in rows] == ["nearest", "ewa"]
    assert all(r["rmse"] >= 0 and r["image"].shape == (24, 32, 4) for r in rows)


def test_noise_reference_values_and_solids():
    np.testing.assert_array_equal(
        noise.perlin([[3.14, 42, 7], [-4.2, 10, 6]]), [0.13691995878400012, 0.14208000000000043]
    )
    p = np.random.default_rng(0).random((10, 3)) * 4
    assert noise.fbm(p).shape == (10,) and (noise.turbulence(p) >= 0).all()
    assert noise.perlin(p.reshape(2, 5, 3)).shape == (2, 5)
    w = noise.wood(p.astype(np.float32), ring_width=0.2)
    assert w.shape == (10, 4) and (w[:, 3] == 1).all()
    b = noise.bombing(p, holes=True, density=1.0)
    assert set(np.unique(b[:, 3])) <= {0.0, 1.0}
    assert noise.marble(p).shape == (10, 4)
    with pytest.raises(errors.InvalidArgumentError):
        noise.wood(p, ring_width="thick")
    with pytest.raises(ValueError, match="perlin1985, improved"):
        noise.perlin(p, kind="simplex")


def test_float32_points_give_float32_noise_near_the_f64_values():
    # 1001 points: eight-point blocks and a tail; negative and lattice points.
    p32 = (np.random.default_rng(3).random((1001, 3), dtype=np.float32) * 200 - 100).astype(np.float32)
    p32[::50] = np.round(p32[::50])
    p32[7] = [np.nan, 1, 2]
    p64 = p32.astype(np.float64)
    for kind, seed in [("improved", None), ("improved", 9), ("perlin1985", None), ("perlin1985", 4)]:
        got = noise.perlin(p32.reshape(7, 143, 3), kind=kind, seed=seed)
        assert got.dtype == np.float32 and got.shape == (7, 143)
        want = noise.perlin(p64, kind=kind, seed=seed)
        assert want.dtype == np.float64
        got = got.reshape(-1)
        assert got[7] == 0 and want[7] == 0
        np.testing.assert_allclose(got, want, rtol=0, atol=2e-6)
    f = noise.fbm(p32, octaves=3)
    assert f.dtype == np.float32
    np.testing.assert_array_equal(f, noise.fbm(p64, octaves=3).astype(np.float32))


def test_envmaps():
    # A constant panorama: every layout and the diffuse map stay constant.
    lat = np.full((16, 32, 3), 0.25, np.float32)
    for to in envmap.KINDS:
        out = envmap.convert(lat, "latlong", to, 8)
        assert out.ndim == 3 and out.shape[2] == 4
    cube = envmap.convert(lat, "latlong", "cube", 8)
    assert cube.shape == (24, 32, 4)
    irr = envmap.irradiance(lat, "latlong", method="exact", size=8)
    np.testing.assert_allclose(irr[..., :3], 0.25, atol=2e-3)
    sh = envmap.sh9(lat, "latlong")
    assert sh.shape == (9, 3) and abs(sh[0, 0] - 0.25 * np.sqrt(4 * np.pi)) < 1e-2
    c = envmap.sample(cube, "cube", [[0, 1, 0], [0, 0, 0]])
    np.testing.assert_allclose(c[0, :3], 0.25, atol=1e-5)
    np.testing.assert_array_equal(c[1], [0, 0, 0, 0])
    with pytest.raises(errors.EnvMapError, match="2 : 1"):
        envmap.convert(np.zeros((10, 10, 3), np.float32), "latlong", "cube", 4)


def test_images_round_trip_and_the_example_runs(tmp_path):
    import runpy
    import sys
    from pathlib import Path

    a = np.random.default_rng(4).random((6, 5, 4)).astype(np.float32)
    texkit.save_image(tmp_path / "a.exr", a)
    np.testing.assert_array_equal(texkit.load_image(tmp_path / "a.exr"), a)
    texkit.save_image(tmp_path / "a.png", a)
    back = texkit.load_image(tmp_path / "a.png")
    assert back.shape == (6, 5, 4) and np.abs(back - a).max() < 0.01
    with pytest.raises(errors.UnknownValueError, match=".png"):
        texkit.save_image(tmp_path / "a.bmp", a)
    example = Path(__file__).resolve().parents[3] / "examples" / "python" / "filters_plane.py"
    out = tmp_path / "filters.png"
    argv = sys.argv
    sys.argv = [str(example), "-o", str(out)]
    try:
        runpy.run_path(str(example), run_name="__main__")
    finally:
        sys.argv = argv
    assert out.stat().st_size > 1000


def test_memory_budget_refuses_before_allocating():
    """TEXKIT_MAX_MEMORY bounds the library in Python too: a texture over
    the budget is a SizeError naming the estimate and the variable."""
    import subprocess
    import sys

    code = (
        "import numpy as np, texkit\n"
        "try:\n"
        "    texkit.Texture.from_array(np.zeros((4096, 4096, 4), np.float32))\n"
        "except texkit.errors.SizeError as e:\n"
        "    print('refused:', e)\n"
    )
    env = dict(os.environ, TEXKIT_MAX_MEMORY="16M")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert "refused:" in out.stdout, out.stdout + out.stderr
    assert "over the memory budget of 16.0 MiB" in out.stdout
    assert "TEXKIT_MAX_MEMORY" in out.stdout


def test_a_panic_is_an_internal_error_not_a_base_exception():
    # Every binding runs its body through one guard; _panic is a binding
    # that panics.
    with pytest.raises(texkit.errors.InternalError, match="boom.*bug in texkit"):
        texkit._native._panic("boom")
    assert issubclass(texkit.errors.InternalError, Exception)
    # The case the issue found (an empty uv map) is an empty result.
    tex = np.ones((1, 8, 8, 3), np.float32)
    assert texkit.texture(tex, np.zeros((1, 0, 0, 2), np.float32)).shape == (1, 0, 0, 3)


def test_documented_errors_are_texkit_errors():
    with pytest.raises(texkit.TexkitError, match="unknown noise 'foo'"):
        texkit.noise.perlin([[1, 2, 3]], kind="foo")
    with pytest.raises(texkit.errors.InvalidArgumentError):
        texkit.TextureSystem(max_memory_mb=-1)


def _texkit_threads():
    """The names of this process's threads that texkit's pools started."""
    names = []
    for t in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{t}/comm") as f:
                names.append(f.read().strip())
        except OSError:
            pass
    return [n for n in names if n.startswith("texkit-")]


def test_set_threads_and_threads_cover_one_pool():
    default = texkit.build_info()["threads"]
    rng = np.random.default_rng(3)
    tex = texkit.Texture.from_array(rng.random((64, 64, 4), dtype=np.float32))
    uv = rng.random((5000, 2), dtype=np.float32)
    want = tex.sample(uv, filter="bilinear")
    try:
        texkit.set_threads(3)
        assert texkit.build_info()["threads"] == 3
        np.testing.assert_array_equal(tex.sample(uv, filter="bilinear"), want)
        # The pool's threads exist, by name, in this process.
        assert len(_texkit_threads()) >= 3
        # threads= on one call: the same results on a pool of that size.
        np.testing.assert_array_equal(tex.sample(uv, filter="bilinear", threads=1), want)
        assert texkit.render(SCENE, width=8, height=8, threads=2).shape == (8, 8, 4)
        for bad in (0, -2, 10**6):
            with pytest.raises(errors.InvalidArgumentError, match="thread"):
                texkit.set_threads(bad)
        with pytest.raises(errors.InvalidArgumentError, match="threads must be a whole number"):
            tex.sample(uv, threads="2")
        # A refused size leaves the pool as it was.
        assert texkit.build_info()["threads"] == 3
    finally:
        texkit.set_threads(None)
    assert texkit.build_info()["threads"] == default
