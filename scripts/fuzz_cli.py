#!/usr/bin/env python3
"""Mutation driver for the texkit CLI (issue 21; figures in docs/RELIABILITY.md).

Mutates real inputs (a scene, an OBJ and a glTF model, a PNG texture, a
CSV of lookups, command-line numbers) with byte flips, truncation, huge
header dimensions and structure-aware edits of TOML, OBJ and glTF; runs
texkit on each under an address-space cap and a timeout; classifies every
run:

  ok          exit 0 and a well-formed output
  error       exit 1 (or 2, a usage error) with one printable line on stderr
  bad-error   exit 1 or 2 but a multi-line or unprintable message, or
              another status
  panic       exit 101 or "panicked" on stderr
  abort       killed by a signal (the memory cap, a stack overflow)
  hang        still running at the timeout
  damaged     a failed run changed an existing output, or left a
              temporary file beside it; or an ok run wrote a broken file

Usage: scripts/fuzz_cli.py [--runs N] [--jobs J] [--seed S] [--timeout T]
       [--mem-gib G] [--texkit PATH] [--keep DIR]

Exit status 1 if any run is a panic, abort, hang, damaged or bad-error.
Failing inputs are copied to --keep (default target/fuzz-cli/failures).
"""

import argparse
import collections
import concurrent.futures as cf
import json
import os
import random
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BOX = os.path.join(ROOT, "crates/texkit/tests/data/BoxTextured.gltf")
SENTINEL = b"an earlier output that a failed run must leave alone\n"
BAD = ("panic", "abort", "hang", "damaged", "bad-error")


def png(w, h, seed=1):
    rows = b"".join(
        b"\x00" + bytes((x * 37 + y * 11 + seed) % 256 for x in range(w * 4))
        for y in range(h)
    )

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(rows))
        + chunk(b"IEND", b"")
    )


SCENE = """[output]
width = 24
height = 24
spp = 1
background = [0.1, 0.1, 0.1]

[camera]
position = [0, 0.5, 3]
look_at = [0, 0, 0]
fov_y = 45

[[textures]]
name = "tex"
file = "tex.png"
filter = "trilinear"
wrap = "repeat"

[[textures]]
name = "checks"
pattern = "checker"
size = 64
squares = 8

[[materials]]
name = "m"
base_color = "tex"
lighting = "lambert"

[[materials]]
name = "c"
base_color = "checks"

[[objects]]
type = "sphere"
material = "m"
segments = 16
rings = 8

[[objects]]
type = "mesh"
file = "model.obj"
material = "c"

[[lights]]
type = "directional"
direction = [-1, -1, -1]
"""

GLTF_SCENE = """[output]
width = 24
height = 24

[camera]
position = [1.5, 1.5, 2.5]
look_at = [0, 0, 0]

[[objects]]
type = "mesh"
file = "model.gltf"
"""

OBJ = """# a textured quad and a triangle
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
v 0 2 0.5
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
f 1/1/1 2/2/1 3/3/1 4/4/1
f 3/3/1 5/1/1 4/4/1
"""

CSV = "u,v,dudx,dvdx,dudy,dvdy\n0.5,0.5,0.01,0,0,0.01\n0.1,0.9,0.2,0.05,0.01,0.3\n-3.5,7.25,0,0,0,0\n"

HUGE = ["0", "-1", "65536", "65537", "4294967295", "4294967296", "18446744073709551615",
        "1e30", "nan", "inf", "-inf", "1e-45", "0.0", "99999999999", "007", "0x10", ""]


def flip(b, rng):
    b = bytearray(b)
    for _ in range(rng.randint(1, 8)):
        if not b:
            break
        i = rng.randrange(len(b))
        op = rng.randrange(4)
        if op == 0:
            b[i] ^= 1 << rng.randrange(8)
        elif op == 1:
            b[i] = rng.randrange(256)
        elif op == 2:
            del b[i]
        else:
            b.insert(i, rng.choice(b"\x00\xff\n\r\"[]{},.-9e"))
    return bytes(b)


def truncate(b, rng):
    return b[: rng.randrange(len(b) + 1)]


def numbers(text, rng):
    """Replaces some numbers of a text with extreme ones."""
    import re

    spans = [m.span() for m in re.finditer(r"-?\d+(\.\d+)?(e-?\d+)?", text)]
    if not spans:
        return text
    out = text
    for a, b in sorted(rng.sample(spans, min(len(spans), rng.randint(1, 3))), reverse=True):
        out = out[:a] + rng.choice(HUGE) + out[b:]
    return out


def toml_edit(text, rng):
    lines = text.splitlines()
    op = rng.randrange(7)
    if op == 0 and lines:
        del lines[rng.randrange(len(lines))]
    elif op == 1 and lines:
        i = rng.randrange(len(lines))
        lines.insert(rng.randrange(len(lines) + 1), lines[i])
    elif op == 2:
        lines.insert(rng.randrange(len(lines) + 1), rng.choice(
            ["bogus = 1", "[[objects]]", "[output]", "width = 1e9", "file = \"/dev/zero\"",
             "file = \"../../../../etc/passwd\"", "x = " + "[" * rng.randint(10, 3000),
             "name = \"\x00\x1b[2J\"", "filter = \"bilinar\"", "size = 65536", "spp = 64",
             "transparency_layers = 100000", "segments = 100000", "rings = 100000"]))
    elif op == 3:
        return numbers(text, rng)
    elif op == 4 and lines:
        i = rng.randrange(len(lines))
        k, _, _ = lines[i].partition("=")
        lines[i] = k + "= " + rng.choice(["\"\"", "[]", "{}", "true", "nan", "-1", "\"x\"", "[[1]]"])
    elif op == 5:
        return flip(text.encode(), rng).decode("utf-8", "replace")
    else:
        return text[: rng.randrange(len(text) + 1)]
    return "\n".join(lines) + "\n"


def obj_edit(text, rng):
    lines = text.splitlines()
    op = rng.randrange(5)
    if op == 0:
        lines.append(rng.choice(["f 1 2 99", "f 0 0 0", "f -1 -2 -30", "f 1/99/1 2 3", "v nan inf -inf",
                                 "mtllib /dev/zero", "usemtl x", "f " + " ".join(["1"] * 1000),
                                 "vt 1e39 -1e39", "o", "g", "f", "f 1", "v 1"]))
    elif op == 1:
        return numbers(text, rng)
    elif op == 2 and lines:
        del lines[rng.randrange(len(lines))]
    elif op == 3:
        return flip(text.encode(), rng).decode("utf-8", "replace")
    else:
        return text[: rng.randrange(len(text) + 1)]
    return "\n".join(lines) + "\n"


def gltf_edit(text, rng):
    try:
        doc = json.loads(text)
    except ValueError:
        return flip(text.encode(), rng).decode("utf-8", "replace")
    op = rng.randrange(8)
    acc = doc.get("accessors", [])
    if op == 0 and acc:
        a = rng.choice(acc)
        a[rng.choice(["componentType", "count", "byteOffset", "type", "bufferView"])] = rng.choice(
            [5120, 5121, 5122, 5123, 5125, 5126, 0, -1, 2**31, 2**32, "VEC9", "SCALAR", 99, None])
    elif op == 1 and doc.get("nodes"):
        n = rng.choice(doc["nodes"])
        n["children"] = [rng.randrange(len(doc["nodes"]) + 2) for _ in range(rng.randint(1, 4))]
    elif op == 2 and doc.get("meshes"):
        p = doc["meshes"][0]["primitives"][0]
        key = rng.choice(list(p["attributes"]) + ["indices", "material", "mode"])
        if key in p["attributes"]:
            p["attributes"][key] = rng.choice([0, 1, 2, 3, 99, -1])
        else:
            p[key] = rng.choice([0, 1, 4, 6, 99, -1])
    elif op == 3 and doc.get("bufferViews"):
        v = rng.choice(doc["bufferViews"])
        v[rng.choice(["byteLength", "byteOffset", "byteStride", "buffer"])] = rng.choice(
            [0, 1, 3, 4, 255, 256, 2**31, 2**32 + 1, -4, 99])
    elif op == 4 and doc.get("buffers"):
        b = doc["buffers"][0]
        b["uri"] = rng.choice(["/dev/zero", "../../../../etc/passwd", "missing.bin",
                               "data:application/octet-stream;base64,AAAA", b.get("uri", "")[:40]])
    elif op == 5:
        # Instancing: many nodes, each naming the next twice.
        k = rng.randint(5, 40)
        doc["nodes"] = [{"children": [i + 1, i + 1]} for i in range(k)] + [{"mesh": 0}]
        doc["scenes"] = [{"nodes": [0]}]
        doc["scene"] = 0
    elif op == 6:
        return numbers(text, rng)
    else:
        return truncate(text.encode(), rng).decode("utf-8", "replace")
    return json.dumps(doc)


def png_edit(b, rng):
    op = rng.randrange(5)
    if op == 0:
        return flip(b, rng)
    if op == 1:
        return truncate(b, rng)
    if op == 2 and len(b) > 24:
        # Huge header dimensions (the CRC is not fixed: both kinds of damage).
        w, h = rng.choice([(65535, 65535), (1, 2**31 - 1), (2**31, 1), (0, 5), (20000, 20000)])
        return b[:16] + struct.pack(">II", w, h) + b[24:]
    if op == 3:
        return png(rng.choice([1, 2, 3, 7, 1024]), rng.choice([1, 5, 40000 // 64]))
    return b"\x89PNG\r\n\x1a\n" + bytes(rng.randrange(256) for _ in range(rng.randrange(64)))


def csv_edit(text, rng):
    op = rng.randrange(4)
    if op == 0:
        return numbers(text, rng)
    if op == 1:
        return text.splitlines()[0] + "\n"
    if op == 2:
        return text + rng.choice(["1,2\n", ",,,\n", "\x00,1,2,3,4,5\n", "a,b,c,d,e,f\n",
                                  "1e400,0,0,0,0,0\n", "\n\n", "u,v\n"])
    return flip(text.encode(), rng).decode("utf-8", "replace")


def case(rng, work, box_text):
    """Writes one mutated case into `work`; returns (argv, outputs, mutated)."""
    tex = png(8, 8)
    with open(os.path.join(work, "tex.png"), "wb") as f:
        f.write(tex)
    with open(os.path.join(work, "model.obj"), "w") as f:
        f.write(OBJ)
    out = os.path.join(work, "out.png")
    kind = rng.choice(["scene", "obj", "gltf", "png-sample", "png-mipmap", "csv", "args"])
    mutated = kind
    if kind == "scene":
        with open(os.path.join(work, "s.toml"), "w") as f:
            f.write(toml_edit(SCENE, rng))
        argv = ["render", "s.toml", "-o", "out.png"]
    elif kind == "obj":
        with open(os.path.join(work, "model.obj"), "w") as f:
            f.write(obj_edit(OBJ, rng))
        with open(os.path.join(work, "s.toml"), "w") as f:
            f.write(SCENE)
        argv = ["render", "s.toml", "-o", "out.png"]
    elif kind == "gltf":
        with open(os.path.join(work, "model.gltf"), "w") as f:
            f.write(gltf_edit(box_text, rng))
        with open(os.path.join(work, "s.toml"), "w") as f:
            f.write(GLTF_SCENE)
        argv = ["render", "s.toml", "-o", "out.png"]
    elif kind in ("png-sample", "png-mipmap"):
        with open(os.path.join(work, "tex.png"), "wb") as f:
            f.write(png_edit(tex, rng))
        with open(os.path.join(work, "uv.csv"), "w") as f:
            f.write(CSV)
        if kind == "png-sample":
            argv = ["sample", "tex.png", "--input", "uv.csv", "--filter",
                    rng.choice(["nearest", "bilinear", "trilinear", "aniso", "ewa", "sat"]),
                    "--output", "out.csv"]
            out = os.path.join(work, "out.csv")
        else:
            argv = ["mipmap", "tex.png", "--out", "levels"]
            out = os.path.join(work, "levels", "level_00.png")
            os.makedirs(os.path.join(work, "levels"), exist_ok=True)
    elif kind == "csv":
        with open(os.path.join(work, "uv.csv"), "w") as f:
            f.write(csv_edit(CSV, rng))
        argv = ["sample", "tex.png", "--input", "uv.csv", "--filter",
                rng.choice(["bilinear", "trilinear", "ewa", "aniso"]), "--output", "out.csv"]
        out = os.path.join(work, "out.csv")
    else:
        pick = rng.randrange(4)
        if pick == 0:
            argv = ["--threads", rng.choice(HUGE + ["1", "2"]), "noise", "--input", "uv.csv"]
            with open(os.path.join(work, "uv.csv"), "w") as f:
                f.write("x,y,z\n0,0,0\n")
            out = None
        elif pick == 1:
            argv = ["warp", "tex.png", "-o", "out.png", "--matrix",
                    " ".join(rng.choice(HUGE + ["1", "0", "2"]) for _ in range(3)) + "; 0 1 0; 0 0 1",
                    "--size", rng.choice(["16x16", "x", "0x0", "1x99999999", "65536x65536",
                                          "8192x8192", "4096x4096", "-1x5", "nanxnan"]),
                    "--method", rng.choice(["inverse", "forward", "two-pass"])]
        elif pick == 2:
            argv = ["--max-memory", rng.choice(["1K", "16M", "64M", "8G", "lots", "-1", "1e3", "1T"]),
                    "warp", "tex.png", "-o", "out.png", "--matrix", "4 0 0; 0 4 0; 0 0 1",
                    "--size", rng.choice(["32x32", "2048x2048", "8192x8192"])]
        else:
            argv = ["noise", "--input", rng.choice(["/dev/zero", "/dev/null", ".", "nothing.csv", "-"]),
                    "--output", "out.csv"]
            out = os.path.join(work, "out.csv")
    return argv, out, mutated


def run_one(args, index):
    rng = random.Random(args.seed * 1_000_003 + index)
    work = tempfile.mkdtemp(prefix="texkit-fuzz-cli-")
    try:
        with open(BOX) as f:
            box_text = f.read()
        argv, out, kind = case(rng, work, box_text)
        if out:
            os.makedirs(os.path.dirname(out), exist_ok=True)
            with open(out, "wb") as f:
                f.write(SENTINEL)
        cap = args.mem_gib << 30

        def limit():
            resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

        start = time.monotonic()
        try:
            p = subprocess.run([args.texkit] + argv, cwd=work, stdin=subprocess.DEVNULL,
                               capture_output=True, timeout=args.timeout, preexec_fn=limit)
        except subprocess.TimeoutExpired:
            return classify_keep(args, index, "hang", kind, argv, work, "", time.monotonic() - start)
        took = time.monotonic() - start
        err = p.stderr.decode("utf-8", "replace")
        if p.returncode == 101 or "panicked" in err:
            cls = "panic"
        elif p.returncode < 0:
            cls = "abort"
        elif p.returncode == 0:
            cls = "ok"
            if out and os.path.exists(out):
                with open(out, "rb") as f:
                    data = f.read()
                if out.endswith(".png") and not data.startswith(b"\x89PNG"):
                    cls = "damaged"
        elif p.returncode in (1, 2):
            lines = err.rstrip("\n").split("\n")
            printable = all(c == "\t" or c >= " " for c in err.rstrip("\n"))
            cls = "error" if len(lines) == 1 and printable and len(err) < 2000 else "bad-error"
            if out:
                try:
                    with open(out, "rb") as f:
                        if f.read() != SENTINEL:
                            cls = "damaged"
                except OSError:
                    cls = "damaged"
        else:
            cls = "bad-error"
        if out:
            leftovers = [n for n in os.listdir(os.path.dirname(out)) if ".tmp" in n]
            if leftovers:
                cls = "damaged"
        return classify_keep(args, index, cls, kind, argv, work, err, took)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def classify_keep(args, index, cls, kind, argv, work, err, took):
    if cls in BAD:
        dest = os.path.join(args.keep, f"{index:06d}-{cls}")
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(work, dest)
        with open(os.path.join(dest, "COMMAND"), "w") as f:
            f.write("texkit " + " ".join(argv) + "\n" + err[-4000:])
    return cls, kind, took, err.strip()[:300]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--mem-gib", type=int, default=12)
    ap.add_argument("--texkit", default=os.path.join(ROOT, "target/debug/texkit"))
    ap.add_argument("--keep", default=os.path.join(ROOT, "target/fuzz-cli/failures"))
    args = ap.parse_args()
    if not os.path.exists(args.texkit):
        sys.exit(f"fuzz_cli.py: {args.texkit} not found; build it with cargo build -p texkit-cli")
    shutil.rmtree(args.keep, ignore_errors=True)
    os.makedirs(args.keep, exist_ok=True)
    counts = collections.Counter()
    by_kind = collections.defaultdict(collections.Counter)
    slowest = []
    examples = {}
    start = time.monotonic()
    with cf.ThreadPoolExecutor(args.jobs) as pool:
        for n, (cls, kind, took, err) in enumerate(pool.map(lambda i: run_one(args, i), range(args.runs)), 1):
            counts[cls] += 1
            by_kind[kind][cls] += 1
            slowest.append((took, kind))
            if cls in BAD:
                examples.setdefault(cls, []).append(err)
            if n % 1000 == 0:
                print(f"{n} runs: {dict(counts)}", file=sys.stderr)
    slowest.sort(reverse=True)
    print(f"runs: {args.runs} in {time.monotonic() - start:.0f} s (seed {args.seed}, {args.jobs} jobs, "
          f"timeout {args.timeout:.0f} s, address space {args.mem_gib} GiB)")
    for cls in ("ok", "error") + BAD:
        print(f"  {cls:10} {counts[cls]}")
    print("by input:")
    for kind in sorted(by_kind):
        print(f"  {kind:11} " + ", ".join(f"{c} {v}" for c, v in sorted(by_kind[kind].items())))
    print("slowest runs: " + ", ".join(f"{t:.2f} s ({k})" for t, k in slowest[:5]))
    for cls, errs in examples.items():
        print(f"{cls}: e.g. {errs[0]!r}")
    return 1 if any(counts[c] for c in BAD) else 0


if __name__ == "__main__":
    sys.exit(main())
