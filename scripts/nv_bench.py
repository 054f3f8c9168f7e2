#!/usr/bin/env python3
"""texkit.texture (nvdiffrast's interface) called repeatedly, as a training
loop calls dr.texture: one 1024^2 RGBA texture, 64^2 lookups a call,
against a prebuilt texkit.Texture's sample on the same lookups (issue 24's
targets: linear and linear-mipmap-linear with mip= within 1.2x; the
pyramid build of a call without mip= reported). Alternated, best of N.

Usage: python scripts/nv_bench.py [--calls 200] [--rounds 5]
"""

import argparse
import time

import numpy as np

import texkit


def best(f, calls, rounds):
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        times.append((time.perf_counter() - t0) / calls)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    tex = rng.random((1, 1024, 1024, 4), dtype=np.float32)
    uv = rng.random((1, 64, 64, 2), dtype=np.float32)
    da = (rng.random((1, 64, 64, 4), dtype=np.float32) * 8 / 1024).astype(np.float32)
    flat, dx, dy = uv.reshape(-1, 2), np.ascontiguousarray(da.reshape(-1, 4)[:, [0, 2]]), np.ascontiguousarray(da.reshape(-1, 4)[:, [1, 3]])
    pre = texkit.Texture.from_array(tex[0], srgb=False)
    mip = texkit.texture_construct_mip(tex)
    out = np.empty((4096, 4), np.float32)
    cases = {
        "Texture.sample bilinear (prebuilt)": lambda: pre.sample(flat, filter="bilinear", out=out),
        "texture linear": lambda: texkit.texture(tex, uv, filter_mode="linear"),
        "Texture.sample trilinear (prebuilt)": lambda: pre.sample(flat, dx, dy, filter="trilinear", out=out),
        "texture linear-mipmap-linear, mip=": lambda: texkit.texture(tex, uv, da, mip=mip),
    }
    seconds = {k: float("inf") for k in cases}
    for _ in range(2):  # alternated
        for k, f in cases.items():
            seconds[k] = min(seconds[k], best(f, a.calls, a.rounds))
    build = best(lambda: texkit.texture(tex, uv, da), 3, 3)
    for k, s in seconds.items():
        print(f"{k:40s} {s * 1e3:8.3f} ms a call")
    print(f"texture linear / Texture.sample bilinear: {seconds['texture linear'] / seconds['Texture.sample bilinear (prebuilt)']:.2f}x (target <= 1.2)")
    r = seconds["texture linear-mipmap-linear, mip="] / seconds["Texture.sample trilinear (prebuilt)"]
    print(f"texture linear-mipmap-linear with mip= / Texture.sample trilinear: {r:.2f}x (target <= 1.2)")
    print(f"texture linear-mipmap-linear without mip= (builds the pyramid): {build * 1e3:.1f} ms a call")


if __name__ == "__main__":
    main()
