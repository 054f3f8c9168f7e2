"""The ``texkit batch`` command line: ``python -m texkit.distributed
maketx|render|sample ...`` parses its arguments here and runs
:mod:`texkit.distributed`'s functions on a Dask cluster."""

from __future__ import annotations

import json
import sys
from typing import Optional, Sequence

from .distributed import MAKETX_OPTIONS, maketx_many, render_frames, render_tiles, sample_table

def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m texkit.distributed maketx|render|sample ...``, which
    ``texkit batch`` runs."""
    import argparse

    ap = argparse.ArgumentParser(prog="texkit batch", description="texkit's batch work on a Dask cluster")
    where = argparse.ArgumentParser(add_help=False)
    g = where.add_mutually_exclusive_group()
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a running Dask scheduler")
    g.add_argument("--workers", type=int, help="workers of a local cluster (default: one a core)")
    where.add_argument("--threads", type=int, help="texkit threads in each local worker (default: cores / workers); texkit --threads N sets it")
    sub = ap.add_subparsers(dest="command", required=True)
    m = sub.add_parser("maketx", parents=[where], help="texkit maketx for every file of a library")
    m.add_argument("inputs", nargs="+", help="a folder, a glob pattern or files")
    m.add_argument("--out", required=True, help="output folder")
    for k, v in MAKETX_OPTIONS.items():
        if isinstance(v, bool):
            m.add_argument(f"--{k}", action="store_true")
        else:
            m.add_argument(f"--{k}", type=type(v), default=v)
    r = sub.add_parser("render", parents=[where], help="frames or tiles of a scene")
    r.add_argument("scene")
    r.add_argument("-o", "--out", required=True, help="output file (tiles) or pattern like f_{:04d}.png (frames)")
    r.add_argument("--tiles", help="NxM: one frame as N x M tiles")
    r.add_argument("--frames", help="a JSON file: a list of override dicts, one a frame")
    r.add_argument("--aov", default="color")
    s = sub.add_parser("sample", parents=[where], help="lookups of a Parquet table")
    s.add_argument("texture")
    s.add_argument("table")
    s.add_argument("-o", "--out", required=True, help="output folder")
    s.add_argument("--uv", default="u,v")
    s.add_argument("--derivatives", help="four columns: du/dx,dv/dx,du/dy,dv/dy")
    s.add_argument("--filter", default="trilinear")
    a = ap.parse_args(argv)
    place = {"client": a.scheduler, "workers": a.workers, "threads": a.threads}
    from .errors import TexkitError

    try:
        if a.command == "maketx":
            inputs = a.inputs[0] if len(a.inputs) == 1 else a.inputs
            opts = {k: getattr(a, k) for k in MAKETX_OPTIONS}
            rep = maketx_many(inputs, a.out, **place, **opts)
        elif a.command == "render":
            if bool(a.tiles) == bool(a.frames):
                ap.error("render takes one of --tiles NxM and --frames FILE.json")
            if a.tiles:
                try:
                    nx, ny = (int(t) for t in a.tiles.lower().split("x"))
                except ValueError:
                    ap.error(f"--tiles {a.tiles}: expected NxM, e.g. 4x4")
                render_tiles(a.scene, (nx, ny), a.out, aov=a.aov, **place)
                print(f"wrote {a.out}", file=sys.stderr)
                return 0
            with open(a.frames, encoding="utf-8") as f:
                frames = json.load(f)
            rep = render_frames(a.scene, frames, a.out, aov=a.aov, **place)
        else:
            deriv = a.derivatives.split(",") if a.derivatives else None
            rep = sample_table(a.texture, a.table, a.out, uv=a.uv.split(","), derivatives=deriv, filter=a.filter, **place)
    except (TexkitError, OSError) as e:
        print(f"texkit batch: {e}", file=sys.stderr)
        return 1
    for f in rep.failed:
        print(f"failed: {f.get('input', f.get('output'))}: {f['error']}", file=sys.stderr)
    print(f"texkit batch {a.command}: {rep}", file=sys.stderr)
    return 0 if rep.ok else 1


