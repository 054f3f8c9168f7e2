#!/usr/bin/env python3
"""The tile cache at scale (issue 25): one 16384^2 texture (2 GB as half
RGBA before its levels), made by `texkit bake` and `texkit maketx`, rendered
on W1's plane under a 64 MB budget. Prints each step's time and peak RSS
(VmHWM, from wait4), and the same `maketx` by OpenImageIO when it is
installed (`maketx` from openimageio-tools).

Usage: python3 scripts/cache_scale.py [--texkit target/release/texkit]
       [--dir /tmp/texkit-cache-scale] [--size 16384] [--budget 64]
Needs about 4 GB of disk per 16384^2 float image and 9 GB of memory for
the bake step; texkit's maketx streams (a band of the input plus the levels
above level 0, about 1.5 GB). --no-oiio skips OpenImageIO's maketx.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import time


def timed(label, cmd):
    """Runs cmd; prints and returns (seconds, peak RSS MB, output)."""
    start = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = p.stdout.read()
    _, status, usage = os.wait4(p.pid, 0)
    seconds = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{out}")
    rss = usage.ru_maxrss / 1024.0
    print(f"{label}: {seconds:.1f} s, peak RSS {rss:.0f} MB")
    return seconds, rss, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--texkit", default="target/release/texkit")
    ap.add_argument("--dir", default="/tmp/texkit-cache-scale")
    ap.add_argument("--size", type=int, default=16384)
    ap.add_argument("--budget", type=float, default=64)
    ap.add_argument("--no-oiio", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.dir, exist_ok=True)
    src = os.path.join(a.dir, "wood.exr")
    tx = os.path.join(a.dir, "wood.tiled.exr")
    if not os.path.exists(src):
        timed(f"texkit bake wood {a.size}^2", [a.texkit, "bake", "wood", "--size", str(a.size), "-o", src])
    _, _, out = timed("texkit maketx (half, zip)", [a.texkit, "maketx", src, "-o", tx])
    print(out.strip().splitlines()[-1])
    oiio = None if a.no_oiio else shutil.which("maketx")
    if oiio:
        timed("OpenImageIO maketx (half, zip)",
              [oiio, src, "-o", os.path.join(a.dir, "wood.oiio.exr"), "-d", "half", "--compression", "zip"])
    else:
        print("OpenImageIO's maketx is not installed (apt-get install openimageio-tools): skipped")
    scene = os.path.join(a.dir, "w1.toml")
    with open(scene, "w") as f:
        f.write(
            f"[output]\nwidth = 1024\nheight = 1024\ntexture_cache_mb = {a.budget}\n\n"
            "[camera]\nposition = [0, 1, 0]\nlook_at = [0, 0.7920884, -0.9781476]\nfov_y = 60\n\n"
            '[[textures]]\nname = "wood"\nfile = "wood.tiled.exr"\nfilter = "trilinear"\n\n'
            '[[materials]]\nname = "ground"\nbase_color = "wood"\nlighting = "unlit"\n\n'
            '[[objects]]\ntype = "quad"\nmaterial = "ground"\n'
            "positions = [[-4000, 0, -1], [4000, 0, -1], [4000, 0, -4000], [-4000, 0, -4000]]\n"
            "uvs = [[-1000, 0.25], [1000, 0.25], [1000, 1000], [-1000, 1000]]\n"
        )
    _, rss, out = timed(f"texkit render W1 from it under {a.budget:.0f} MB",
                        [a.texkit, "render", scene, "-o", os.path.join(a.dir, "w1.png"), "--stats"])
    print(out.strip().splitlines()[-1])
    print(f"peak RSS {rss:.0f} MB (target < 300: {'met' if rss < 300 else 'NOT MET'})")
    m = re.search(r"peak ([0-9.]+) of", out)
    if m:
        print(f"peak cache {float(m.group(1)):.1f} MB of {a.budget:.0f}")


if __name__ == "__main__":
    main()
