"""texkit.distributed on a real Dask LocalCluster of 2 worker processes on
loopback (memory_limit 1 GiB each), no mocks."""

import os
import subprocess
import threading
import time

import numpy as np
import pytest

import texkit

distributed = pytest.importorskip("distributed")
pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")

from texkit import distributed as tkd  # noqa: E402


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    faults = tmp_path_factory.mktemp("faults")
    # The workers' fault folder: a task fails its first attempt where a
    # test armed its key (see _inject_fault).
    cl = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        memory_limit="1GiB",
        env={
            "RAYON_NUM_THREADS": "1",
            tkd.FAULTS_ENV: str(faults),
            "TEXKIT_TX_CACHE": str(tmp_path_factory.mktemp("tx")),
        },
    )
    client = distributed.Client(cl)
    yield client, faults
    client.close()
    cl.close()


def textures(folder, n=32, size=512):
    folder.mkdir(exist_ok=True)
    rng = np.random.default_rng(7)
    paths = []
    for i in range(n):
        base = rng.random((size // 16, size // 16, 3), dtype=np.float32)
        img = np.kron(base, np.ones((16, 16, 1), np.float32)) * (0.5 + 0.5 * rng.random((size, size, 1), dtype=np.float32))
        p = folder / f"tex_{i:02d}.png"
        texkit.save_image(p, img)
        paths.append(p)
    return paths


def arm_faults(faults, keys):
    """Make the first attempt of each task keyed by `keys` fail."""
    import hashlib

    for k in keys:
        (faults / (hashlib.sha1(k.encode()).hexdigest() + ".fail")).touch()


def test_maketx_many_equals_serial_maketx_skips_and_retries(cluster, tmp_path, texkit_bin):
    client, faults = cluster
    inputs = textures(tmp_path / "in")
    out = tmp_path / "out"
    outs = [str(out / (p.stem + ".exr")) for p in inputs]
    # Three tasks fail their first attempt: retries=2 carries the run.
    arm_faults(faults, outs[:3])
    rep = tkd.maketx_many(tmp_path / "in", out, client=client, progress=False)
    assert rep.ok, rep.failed
    assert not list(faults.glob("*.fail")), "every armed fault fired"
    assert len(rep.done) == 32 and rep.tasks == 32
    assert len(rep.workers) == 2, rep.workers
    serial = tmp_path / "serial"
    serial.mkdir()
    for p in inputs:
        s = serial / (p.stem + ".exr")
        subprocess.run([texkit_bin, "maketx", str(p), "-o", str(s)], check=True, capture_output=True)
        assert s.read_bytes() == (out / (p.stem + ".exr")).read_bytes(), p
    # A second call executes nothing.
    again = tkd.maketx_many(tmp_path / "in", out, client=client, progress=False)
    assert again.tasks == 0 and len(again.skipped) == 32, str(again)
    # A touched input with the same bytes is still skipped; a changed one is redone.
    os.utime(inputs[0], None)
    texkit.save_image(inputs[1], np.zeros((64, 64, 3), np.float32))
    third = tkd.maketx_many([str(p) for p in inputs], out, client=client, progress=False)
    assert third.tasks == 1 and [d["input"] for d in third.done] == [str(inputs[1])], str(third)
    assert not list(out.glob(".*tmp-*"))


def test_bad_inputs_fail_alone(cluster, tmp_path):
    client, _ = cluster
    inputs = textures(tmp_path / "in", n=3, size=64)
    bad = tmp_path / "in" / "broken.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n not really")
    missing = tmp_path / "in" / "missing.png"
    rep = tkd.maketx_many([*map(str, inputs), str(bad), str(missing)], tmp_path / "out", client=client, progress=False)
    assert len(rep.done) == 3
    assert sorted(f["input"] for f in rep.failed) == sorted([str(bad), str(missing)])
    for f in rep.failed:
        assert f["input"] in f["error"] or os.path.basename(f["input"]) in f["error"], f["error"]
    with pytest.raises(texkit.InvalidArgumentError, match="unknown maketx option"):
        tkd.maketx_many(inputs, tmp_path / "out", client=client, tiles=3)


def test_a_killed_worker_is_replaced_and_the_run_completes(cluster, tmp_path):
    client, _ = cluster
    inputs = textures(tmp_path / "in", n=32, size=768)
    out = tmp_path / "out"
    result = {}
    run = threading.Thread(target=lambda: result.update(rep=tkd.maketx_many(tmp_path / "in", out, client=client, progress=False)))
    run.start()
    # Kill a worker once the run is under way.
    deadline = time.time() + 60
    while time.time() < deadline and len(list(out.glob("*.exr"))) < 2:
        time.sleep(0.05)
    pids = list(client.run(os.getpid).values())
    os.kill(pids[0], 9)
    run.join(300)
    rep = result["rep"]
    assert rep.ok, rep.failed
    assert len(rep.done) == 32
    reference = tmp_path / "ref"
    reference.mkdir()
    for p in inputs[::5]:
        texkit.maketx(p, reference / (p.stem + ".exr"))
        assert (reference / (p.stem + ".exr")).read_bytes() == (out / (p.stem + ".exr")).read_bytes()
    assert not list(out.glob(".*tmp-*")), list(out.glob(".*"))
    client.wait_for_workers(2, timeout=60)


SCENE = """
[output]
width = 512
height = 512
spp = 2
[camera]
position = [0, 1.2, 3]
look_at = [0, 0.5, 0]
fov_y = 50
[[textures]]
name = "card"
pattern = "test_card"
size = 128
filter = "ewa"
[[materials]]
name = "m"
base_color = "card"
lighting = "unlit"
[[objects]]
type = "quad"
material = "m"
positions = [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]]
uvs = [[0, 0], [3, 0], [3, 3], [0, 3]]
"""


def test_render_tiles_and_frames_equal_single_renders(cluster, tmp_path):
    client, _ = cluster
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    whole = texkit.render(scene)
    tiled = tkd.render_tiles(scene, (4, 4), tmp_path / "t.exr", client=client, progress=False)
    assert np.array_equal(tiled, whole)
    assert np.array_equal(texkit.load_image(tmp_path / "t.exr", srgb=False)[..., :4], whole)
    frames = [{"camera": {"position": [np.sin(i) * 3, 1.2, np.cos(i) * 3]}} for i in range(8)]
    rep = tkd.render_frames(scene, frames, str(tmp_path / "f_{:02d}.exr"), client=client, progress=False)
    assert rep.ok and len(rep.done) == 8
    import tomllib

    base = tomllib.loads(SCENE)
    for i, f in enumerate(frames):
        single = texkit.render({**base, "camera": {**base["camera"], **f["camera"]}})
        got = texkit.load_image(tmp_path / f"f_{i:02d}.exr", srgb=False)
        assert np.array_equal(got[..., :4], single), i
    with pytest.raises(texkit.InvalidArgumentError, match="one file for every frame"):
        tkd.render_frames(scene, frames, "same.png", client=client)


def test_sample_table_keeps_rows_and_matches_texture_sample(cluster, tmp_path):
    client, _ = cluster
    tex_path = tmp_path / "t.png"
    rng = np.random.default_rng(3)
    texkit.save_image(tex_path, rng.random((256, 256, 3), dtype=np.float32))
    n, parts = 2_000_000, 8
    uv = rng.random((n, 2), dtype=np.float32) * 3 - 1
    uv[12345] = np.nan  # the border colour
    d = (rng.random((n, 4), dtype=np.float32) - 0.5) * 0.02
    df = pd.DataFrame(
        {"id": np.arange(n), "u": uv[:, 0], "v": uv[:, 1], "dudx": d[:, 0], "dvdx": d[:, 1], "dudy": d[:, 2], "dvdy": d[:, 3]}
    )
    table = tmp_path / "table"
    table.mkdir()
    for i in range(parts):
        df.iloc[i * n // parts : (i + 1) * n // parts].to_parquet(table / f"part.{i}.parquet", index=False)
    out = tmp_path / "out"
    rep = tkd.sample_table(tex_path, table, out, derivatives=("dudx", "dvdx", "dudy", "dvdy"), client=client, progress=False)
    assert rep.ok, rep.failed and len(rep.done) == parts
    got = pd.read_parquet(out)
    assert len(got) == n and np.array_equal(got["id"].to_numpy(), np.arange(n))
    assert list(got.columns) == list(df.columns) + ["r", "g", "b", "a"]
    assert all(got[c].dtype == np.float32 for c in "rgba")
    want = texkit.Texture.load(tex_path).sample(uv, d[:, :2], d[:, 2:], filter="trilinear")
    assert np.abs(got[list("rgba")].to_numpy() - want).max() <= 1e-6
    assert np.array_equal(got.loc[12345, list("rgba")].to_numpy(np.float32), np.zeros(4, np.float32))
    # Missing columns, a missing derivative, a corrupt partition.
    with pytest.raises(texkit.InvalidArgumentError, match="no column.*dudz"):
        tkd.sample_table(tex_path, table, out, derivatives=("dudx", "dvdx", "dudy", "dudz"), client=client)
    (table / "part.3.parquet").write_bytes(b"PAR1 garbage PAR1")
    rep = tkd.sample_table(tex_path, table, tmp_path / "out2", derivatives=("dudx", "dvdx", "dudy", "dvdy"), client=client, progress=False)
    assert len(rep.done) == parts - 1 and len(rep.failed) == 1
    assert "part.3.parquet" in rep.failed[0]["error"]


def test_a_local_cluster_is_started_and_an_unreachable_scheduler_fails_fast(tmp_path):
    inputs = textures(tmp_path / "in", n=4, size=64)
    rep = tkd.maketx_many(inputs, tmp_path / "out", workers=2, progress=False)
    assert rep.ok and len(rep.done) == 4
    started = time.time()
    with pytest.raises(texkit.errors.DistributedError, match="tcp://127.0.0.1:9"):
        tkd.maketx_many(inputs, tmp_path / "out2", client="tcp://127.0.0.1:9")
    assert time.time() - started < 15
    # threads= is each local worker's texkit pool.
    with tkd._client(None, workers=1, threads=3) as c:
        assert list(c.run(lambda: __import__("texkit").build_info()["threads"]).values()) == [3]


def test_the_cli_runs_the_module(tmp_path, texkit_bin):
    inputs = textures(tmp_path / "in", n=2, size=64)
    env = {**os.environ, "TEXKIT_PYTHON": os.sys.executable}
    p = subprocess.run(
        [texkit_bin, "--threads", "1", "batch", "maketx", str(tmp_path / "in"), "--out", str(tmp_path / "out"), "--workers", "2"],
        capture_output=True,
        text=True,
        env=env,
    )
    assert p.returncode == 0, p.stderr
    assert "2 done, 0 skipped, 0 failed" in p.stderr
    assert sorted(os.listdir(tmp_path / "out")) == ["tex_00.exr", "tex_01.exr", "texkit-manifest.json"]


def test_sample_table_reads_tiled_files_through_the_tile_cache(cluster, tmp_path):
    client, _ = cluster
    rng = np.random.default_rng(5)
    png = tmp_path / "t.png"
    texkit.save_image(png, rng.random((128, 128, 3), dtype=np.float32))
    tiled = tmp_path / "t.exr"
    texkit.maketx(png, tiled, tile=16)
    n = 20_000
    uv = rng.random((n, 2), dtype=np.float32)
    table = tmp_path / "table.parquet"
    pd.DataFrame({"u": uv[:, 0], "v": uv[:, 1]}).to_parquet(table, index=False)
    rep = tkd.sample_table(tiled, table, tmp_path / "out", filter="bilinear", client=client, progress=False)
    assert rep.ok and rep.done[0]["rows"] == n
    got = pd.read_parquet(tmp_path / "out")[list("rgba")].to_numpy()
    want = texkit.TextureSystem().sample(tiled, uv, filter="bilinear")
    assert np.abs(got - want).max() <= 1e-6


def test_untiled_images_sample_through_the_cache_under_the_workers_memory_limit(cluster, tmp_path):
    """A single-level tiled EXR (what save_image writes; the cache once
    refused it) and a PNG through sample_table: the EXR through each
    worker's tile cache, from a tiled copy, the PNG in memory; the workers'
    texkit budget is their memory_limit (1 GiB)."""
    client, _ = cluster
    rng = np.random.default_rng(9)
    n = 5_000
    uv = rng.random((n, 2), dtype=np.float32) * 2 - 0.5
    table = tmp_path / "table.parquet"
    pd.DataFrame({"u": uv[:, 0], "v": uv[:, 1]}).to_parquet(table, index=False)
    pixels = rng.random((96, 80, 4), dtype=np.float32)
    for name in ["t.exr", "t.png"]:
        path = tmp_path / name
        texkit.save_image(path, pixels)
        out = tmp_path / f"out_{name}"
        rep = tkd.sample_table(path, table, out, filter="bilinear", client=client, progress=False)
        assert rep.ok, rep.failed
        got = pd.read_parquet(out)[list("rgba")].to_numpy()
        want = texkit.Texture.load(path).sample(uv, filter="bilinear")
        assert np.abs(got - want).max() <= 1e-6, name
    budgets = client.run(lambda: texkit.build_info()["memory_budget"])
    assert set(budgets.values()) <= {str(1 << 30)}, budgets
    assert str(1 << 30) in budgets.values()
    # Parts of an earlier, longer table in the output folder are removed.
    out = tmp_path / "out_t.png"
    (out / "part.000007.parquet").write_bytes(b"earlier")
    rep = tkd.sample_table(tmp_path / "t.png", table, out, filter="bilinear", client=client, progress=False)
    assert rep.ok and rep.removed == [str(out / "part.000007.parquet")]
    assert sorted(os.listdir(out)) == ["part.000000.parquet"]


def test_the_texture_system_takes_untiled_images(tmp_path):
    rng = np.random.default_rng(2)
    pixels = rng.random((50, 70, 4), dtype=np.float32)
    ts = texkit.TextureSystem(tx_dir=tmp_path / "tx")
    uv = rng.random((1000, 2), dtype=np.float32)
    for name in ["a.exr", "a.png"]:
        path = tmp_path / name
        texkit.save_image(path, pixels)
        want = texkit.Texture.load(path).sample(uv, filter="bilinear")
        assert np.abs(ts.sample(path, uv, filter="bilinear") - want).max() <= 1e-6
    s = ts.stats()
    assert (s["untiled_images"], s["untiled_converted"]) == (2, 2)
    assert len(os.listdir(tmp_path / "tx")) == 2
    info = texkit.build_info()
    assert int(info["memory_budget"]) >= 16 << 20 and info["memory_budget_source"]


def test_without_dask_import_texkit_works_and_the_functions_name_the_install(tmp_path):
    code = (
        "import sys; sys.modules['distributed'] = None; sys.modules['dask'] = None\n"
        "import texkit\n"
        "from texkit import distributed as d\n"
        "try:\n"
        "    d.maketx_many([], 'out')\n"
        "except texkit.errors.MissingDependencyError as e:\n"
        "    print(e)\n"
    )
    p = subprocess.run([os.sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "pip install 'texkit[dask]'" in p.stdout, p.stdout
