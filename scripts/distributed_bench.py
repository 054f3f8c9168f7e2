#!/usr/bin/env python3
"""texkit.distributed on this machine (issue 23's benchmark): maketx of 64
textures on LocalClusters of 1 and 2 workers, and sample_table against
Texture.sample in one process on the same rows, counting all scheduling
and Parquet I/O. Prints the figures docs/PERFORMANCE.md quotes.

Usage: python scripts/distributed_bench.py [--dir /tmp/texkit-dist-bench]
       [--textures 64] [--size 1024] [--rows 2000000,20000000] [--parts 16]
Run with the Python that has texkit and its dask extra (target/py-venv
after test.sh, or `pip install './crates/texkit-py[dask]'`).
"""

import argparse
import os
import shutil
import time

import numpy as np


def cluster(n):
    import distributed

    cl = distributed.LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        env={"RAYON_NUM_THREADS": "1"},
    )
    return cl, distributed.Client(cl)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", default="/tmp/texkit-dist-bench")
    ap.add_argument("--textures", type=int, default=64)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--rows", default="2000000,20000000")
    ap.add_argument("--parts", type=int, default=16)
    ap.add_argument("--skip-maketx", action="store_true")
    a = ap.parse_args()
    import pandas as pd

    import texkit
    from texkit import distributed as tkd

    shutil.rmtree(a.dir, ignore_errors=True)
    src = os.path.join(a.dir, "in")
    os.makedirs(src)
    rng = np.random.default_rng(1)
    for i in range(a.textures):
        base = rng.random((a.size // 32, a.size // 32, 3), dtype=np.float32)
        img = np.kron(base, np.ones((32, 32, 1), np.float32)) * (0.6 + 0.4 * rng.random((a.size, a.size, 1), dtype=np.float32))
        texkit.save_image(os.path.join(src, f"t{i:03d}.png"), img)
    if a.skip_maketx:
        a.textures = 0
    print(f"maketx of {a.textures} textures of {a.size}^2 (PNG, half, zip), one thread a worker:")
    seconds = {}
    for n in (1, 2, 1, 2) if a.textures else ():
        cl, client = cluster(n)
        try:
            client.run(lambda: __import__("texkit"))  # imports outside the timing
            out = os.path.join(a.dir, f"out{n}")
            shutil.rmtree(out, ignore_errors=True)
            t0 = time.perf_counter()
            rep = tkd.maketx_many(src, out, client=client, progress=False)
            dt = time.perf_counter() - t0
            assert rep.ok and len(rep.done) == a.textures, rep
            seconds[n] = min(seconds.get(n, dt), dt)
            print(f"  {n} worker(s): {dt:.2f} s ({len(rep.workers)} worker pids)")
        finally:
            client.close()
            cl.close()
    if seconds:
        print(f"  2 workers against 1 (best of 2 each): {seconds[1] / seconds[2]:.2f}x (target >= 1.7x)")

    tex_path = os.path.join(a.dir, "texture.png")
    texkit.save_image(tex_path, rng.random((1024, 1024, 3), dtype=np.float32))
    tex = texkit.Texture.load(tex_path)
    cl, client = cluster(os.cpu_count() or 1)
    try:
        for n in (int(r) for r in a.rows.split(",")):
            uv = rng.random((n, 2), dtype=np.float32) * 4 - 2
            d = np.exp(rng.uniform(np.log(1e-4), np.log(0.05), (n, 4))).astype(np.float32) * rng.choice([-1, 1], (n, 4))
            table = os.path.join(a.dir, f"table{n}")
            os.makedirs(table)
            k = a.parts
            for i in range(k):
                s = slice(i * n // k, (i + 1) * n // k)
                pd.DataFrame(
                    {"u": uv[s, 0], "v": uv[s, 1], "dudx": d[s, 0], "dvdx": d[s, 1], "dudy": d[s, 2], "dvdy": d[s, 3]}
                ).to_parquet(os.path.join(table, f"part.{i:04d}.parquet"), index=False)
            single = []
            for _ in range(3):
                t0 = time.perf_counter()
                tex.sample(uv, d[:, :2], d[:, 2:], filter="trilinear")
                single.append(time.perf_counter() - t0)
            dist = []
            for _ in range(2):
                out = os.path.join(a.dir, f"out_table{n}")
                shutil.rmtree(out, ignore_errors=True)
                t0 = time.perf_counter()
                rep = tkd.sample_table(
                    tex_path, table, out, derivatives=("dudx", "dvdx", "dudy", "dvdy"), client=client, progress=False
                )
                dist.append(time.perf_counter() - t0)
                assert rep.ok, rep.failed
            # The same Parquet reads and writes with no lookups: the ceiling
            # the I/O sets.
            import dask.dataframe as dd

            io = []
            for _ in range(2):
                out = os.path.join(a.dir, f"out_io{n}")
                shutil.rmtree(out, ignore_errors=True)
                t0 = time.perf_counter()
                ddf = dd.read_parquet(table, split_row_groups=False)
                zero = np.float32(0)
                ddf = ddf.assign(r=zero, g=zero, b=zero, a=zero)
                ddf.to_parquet(out, write_index=False, compression="snappy", use_dictionary=False, compute=False).compute()
                io.append(time.perf_counter() - t0)
            s1, s2 = min(single), min(dist)
            print(f"Parquet I/O alone (no lookups), {n:,} rows: {n / min(io) / 1e6:.2f} M rows/s ({min(io):.2f} s)")
            print(
                f"sample_table, {n:,} rows in {k} partitions, trilinear: {n / s2 / 1e6:.2f} M rows/s end to end "
                f"({s2:.2f} s); Texture.sample in one process {n / s1 / 1e6:.2f} M/s ({s1:.2f} s): "
                f"{s1 / s2:.2f} of it (target >= 0.5)"
            )
            shutil.rmtree(table)
    finally:
        client.close()
        cl.close()


if __name__ == "__main__":
    main()
