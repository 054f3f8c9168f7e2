#!/usr/bin/env python3
"""The tile cache's benchmark (issue 25): 16 textures of 2048^2 RGBA half,
tiled and mip-mapped without compression (about 715 MB of files), on a
1024^2 grazing-angle plane (W1's camera), rendered by `texkit render`:

- under a 16 MB budget with max_open_files = 8: peak RSS (VmHWM, from
  wait4) against the same scene with constant colours instead of textures
  (the baseline), the cache's hit rate, redundant and unique bytes, peak
  open files;
- under an unlimited budget: the time it is compared with.

Everything is generated with `texkit bake` and `texkit maketx` into a
scratch folder (kept between runs; --fresh remakes it).

Usage: python3 scripts/cache_bench.py [--texkit target/release/texkit]
       [--dir /tmp/texkit-cache-bench] [--size 2048] [--fresh]
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import time

KINDS = ["wood", "marble", "bombing", "checker", "zone_plate", "test_card"]


def run(cmd):
    """Runs cmd; returns (seconds, peak RSS in MB, stderr)."""
    start = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{err}")
    return time.perf_counter() - start, usage.ru_maxrss / 1024.0, err


def make_textures(texkit, d, size, fresh):
    if fresh and os.path.isdir(d):
        shutil.rmtree(d)
    os.makedirs(d, exist_ok=True)
    names = []
    for i in range(16):
        exr = os.path.join(d, f"t{i:02}.exr")
        names.append(os.path.basename(exr))
        if os.path.exists(exr):
            continue
        src = os.path.join(d, f"t{i:02}.src.exr")
        kind = KINDS[i % len(KINDS)]
        lo = -1 - i // len(KINDS)
        args = [texkit, "bake", kind, "--size", str(size), "-o", src]
        if kind in ("wood", "marble", "bombing"):
            args += [f"--min={lo},{lo},{lo}", f"--max={-lo},{-lo},{-lo}"]
        subprocess.run(args, check=True, capture_output=True)
        subprocess.run([texkit, "maketx", src, "-o", exr, "--format", "half", "--compression", "none"],
                       check=True, capture_output=True)
        os.remove(src)
    total = sum(os.path.getsize(os.path.join(d, n)) for n in names)
    return names, total


def scene(names, budget_mb, max_open, textured):
    out = [
        "[output]\nwidth = 1024\nheight = 1024\n",
        f"texture_cache_mb = {budget_mb}\nmax_open_files = {max_open}\n\n",
        "[camera]\nposition = [0, 1, 0]\nlook_at = [0, 0.7920884, -0.9781476]\nfov_y = 60\n\n",
    ]
    # A 4 x 4 grid of quads from the camera's feet to the horizon, each its
    # own texture, u = x / 2 and v = -z / 2: level 0 at the camera's feet
    # (about a texel a pixel), every coarser level towards the horizon.
    xs = [-4000, -3, 0, 3, 4000]
    zs = [-1, -4, -16, -64, -4000]
    for i, name in enumerate(names):
        a, b = i % 4, i // 4
        x0, x1, z0, z1 = xs[a], xs[a + 1], zs[b], zs[b + 1]
        if textured:
            out.append(f'[[textures]]\nname = "t{i}"\nfile = "{name}"\nfilter = "trilinear"\n\n')
            colour = f'"t{i}"'
        else:
            colour = f"[{(i % 4) / 4}, {(i // 4) / 4}, 0.5]"
        out.append(f'[[materials]]\nname = "m{i}"\nbase_color = {colour}\nlighting = "unlit"\n\n')
        uv = lambda x, z: f"[{x / 2}, {-z / 2}]"
        out.append(
            f'[[objects]]\ntype = "quad"\nmaterial = "m{i}"\n'
            f"positions = [[{x0}, 0, {z0}], [{x1}, 0, {z0}], [{x1}, 0, {z1}], [{x0}, 0, {z1}]]\n"
            f"uvs = [{uv(x0, z0)}, {uv(x1, z0)}, {uv(x1, z1)}, {uv(x0, z1)}]\n\n"
        )
    return "".join(out)


def stat(err, pattern):
    m = re.search(pattern, err)
    if not m:
        sys.exit(f"no '{pattern}' in:\n{err}")
    return float(m.group(1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--texkit", default="target/release/texkit")
    ap.add_argument("--dir", default="/tmp/texkit-cache-bench")
    ap.add_argument("--size", type=int, default=2048)
    ap.add_argument("--budget", type=float, default=16)
    ap.add_argument("--fresh", action="store_true")
    a = ap.parse_args()
    names, total = make_textures(a.texkit, a.dir, a.size, a.fresh)
    print(f"16 textures of {a.size}^2 half RGBA, tiled: {total / 2**20:.0f} MB of files in {a.dir}")
    paths = {}
    for key, budget, max_open, textured in [
        ("baseline", 1024, 100, False),
        ("small", a.budget, 8, True),
        ("unlimited", 4096, 100, True),
    ]:
        p = os.path.join(a.dir, f"{key}.toml")
        with open(p, "w") as f:
            f.write(scene(names, budget, max_open, textured))
        paths[key] = p
    render = lambda key, *more: run([a.texkit, "render", paths[key], "-o", os.path.join(a.dir, f"{key}.png"),
                                     "--stats", *more])
    _, base_rss, _ = render("baseline")
    t_small, rss, err = render("small")
    t_big, _, err_big = render("unlimited")
    _, _, warm_small = render("small", "--repeat", "3")
    _, _, warm_big = render("unlimited", "--repeat", "3")
    ms = lambda e: stat(e, r"in ([0-9.]+) ms")
    hit = stat(err, r"hit rate ([0-9.]+)%")
    read_mb = stat(err, r"tiles read \(([0-9.]+) MB\)")
    redundant_mb = stat(err, r"redundant \(([0-9.]+) MB\)")
    peak_open = stat(err, r"peak ([0-9]+) open")
    peak_cache = stat(err, r"peak ([0-9.]+) of")
    print(err.strip().splitlines()[-1])
    print(f"peak RSS: {rss:.1f} MB; baseline (constant colours) {base_rss:.1f} MB; "
          f"limit {a.budget:.0f} + baseline + 64 = {a.budget + base_rss + 64:.1f} MB: "
          f"{'met' if rss <= a.budget + base_rss + 64 else 'NOT MET'}")
    print(f"peak cache {peak_cache:.3f} MB of {a.budget:.0f}; hit rate {hit:.2f}% (target >= 95: "
          f"{'met' if hit >= 95 else 'NOT MET'}); redundant {redundant_mb:.1f} MB against unique "
          f"{read_mb - redundant_mb:.1f} MB ({'met' if redundant_mb <= read_mb - redundant_mb else 'NOT MET'})")
    print(f"peak open files {peak_open:.0f} with max_open_files = 8 (target <= 9: "
          f"{'met' if peak_open <= 9 else 'NOT MET'})")
    print(f"frame, cold: {ms(err):.1f} ms against {ms(err_big):.1f} ms unlimited = "
          f"{ms(err) / ms(err_big):.2f}x (target <= 2); process {t_small:.2f} s against {t_big:.2f} s")
    print(f"frame, warm (fastest of 3): {ms(warm_small):.1f} ms against {ms(warm_big):.1f} ms unlimited = "
          f"{ms(warm_small) / ms(warm_big):.2f}x")


if __name__ == "__main__":
    main()
