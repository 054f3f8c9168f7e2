"""texkit.TextureSystem: tiled files made by `texkit maketx`, read through
the tile cache, against the same texels in memory."""

import subprocess

import numpy as np
import pytest

import texkit


@pytest.fixture(scope="module")
def tiled(tmp_path_factory, texkit_bin):
    d = tmp_path_factory.mktemp("cache")
    rng = np.random.default_rng(7)
    img = rng.random((300, 200, 4), dtype=np.float32)
    src = d / "src.exr"
    texkit.save_image(src, img)
    out = d / "t.exr"
    subprocess.run([texkit_bin, "maketx", str(src), "-o", str(out), "--format", "float", "--tile", "32"],
                   check=True, capture_output=True)
    return out


def test_lookups_match_the_file_read_into_memory(tiled):
    ts = texkit.TextureSystem(max_memory_mb=1)
    cached = ts.texture(tiled)
    memory = texkit.Texture.from_array(cached.levels()[0])
    rng = np.random.default_rng(1)
    uv = rng.random((5000, 2), dtype=np.float32) * 3 - 1
    dx = (rng.random((5000, 2), dtype=np.float32) - 0.5) * 0.02
    dy = (rng.random((5000, 2), dtype=np.float32) - 0.5) * 0.02
    for f in ("nearest", "bilinear", "trilinear", "ewa"):
        got = ts.sample(tiled, uv, dx, dy, filter=f, wrap="repeat")
        want = memory.sample(uv, dx, dy, filter=f, wrap="repeat")
        # The in-memory pyramid is rebuilt from level 0 with the same box
        # filter, and the AVX2 forms agree with the scalar ones to 1e-6.
        assert np.abs(got - want).max() <= 2e-5, f
    s = ts.stats()
    assert s["tiles_read"] > 0 and 0 < s["hit_rate"] <= 1
    assert s["peak_cache_bytes"] <= s["budget_bytes"] + int(texkit.build_info()["threads"]) * 32 * 32 * 16
    assert set(s) >= {"bytes_read", "redundant_tiles", "peak_open_files", "io_seconds", "evictions"}


def test_bad_budgets_files_and_filters_raise_texkit_errors(tiled, tmp_path):
    with pytest.raises(texkit.TexkitError, match="minimum"):
        texkit.TextureSystem(max_memory_mb=0.001)
    with pytest.raises(texkit.TexkitError):
        texkit.TextureSystem(on_missing="maybe")
    ts = texkit.TextureSystem(tx_dir=tmp_path / "tx")
    png = tmp_path / "flat.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n truncated")
    with pytest.raises(texkit.TexkitError, match="flat.png"):
        ts.texture(png)
    with pytest.raises(texkit.TexkitError, match="ewa"):
        ts.sample(tiled, np.zeros((1, 2), np.float32), filter="sat")
    ts.texture(tiled)
    assert ts.stats()["files"] == 1
    ts.invalidate(tiled)
    assert ts.stats()["files"] == 0


def test_a_udim_set_reads_across_its_seams(tmp_path, texkit_bin):
    # Two tiles cut from one image: the set reads as the image does.
    rng = np.random.default_rng(3)
    whole = rng.random((64, 128, 4), dtype=np.float32)
    for name, part in (("1001", whole[:, :64]), ("1002", whole[:, 64:]), ("whole", whole)):
        src = tmp_path / f"{name}.src.exr"
        texkit.save_image(src, np.ascontiguousarray(part))
        subprocess.run([texkit_bin, "maketx", str(src), "-o", str(tmp_path / f"wall.{name}.exr"),
                        "--format", "float", "--tile", "16", "--wrap", "border"],
                       check=True, capture_output=True)
    ts = texkit.TextureSystem()
    uv = np.stack([rng.random(4000) * 2, rng.random(4000)], axis=1).astype(np.float32)
    d = np.full((4000, 2), 0.004, np.float32)
    got = ts.sample(tmp_path / "wall.<UDIM>.exr", uv, d, d * [1, -1], filter="ewa")
    want = ts.sample(tmp_path / "wall.whole.exr", uv * [0.5, 1], d * [0.5, 1], d * [0.5, -1], filter="ewa")
    assert np.abs(got - want).max() <= 1e-6
    assert ts.stats()["files"] == 3
