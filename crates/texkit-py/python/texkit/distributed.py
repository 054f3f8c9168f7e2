"""Batch work over a Dask cluster: a texture library through ``maketx``,
the frames of an animation or the tiles of one large frame, and lookups
of a Parquet table of uv coordinates too large for one process.

It needs Dask (``pip install 'texkit[dask]'``: ``dask[distributed,dataframe]``
and ``pyarrow``); ``import texkit`` works without it, and these functions
then raise :class:`~texkit.errors.MissingDependencyError` naming the install.

Every function takes ``client``:

- ``None`` (the default): a ``LocalCluster`` on loopback (``127.0.0.1``, no
  dashboard, worker processes, one per core or ``workers``, each task
  single-threaded inside its worker with ``threads`` texkit threads
  (default cores / workers, set as ``RAYON_NUM_THREADS``), started for the
  call and closed after it;
- a scheduler address (``"tcp://host:8786"``): that cluster, whose workers
  must have texkit installed and reach the same paths (a shared file
  system), and set their own threads (``RAYON_NUM_THREADS``); an address
  not answering within 10 s is a :class:`~texkit.errors.DistributedError`
  naming it;
- a ``distributed.Client``: used as it is.

Outputs are written under a temporary name and renamed, so a worker killed
mid-task leaves no partial file under an output's name (its temporary file
is removed at the end of the run); the scheduler re-runs the task
elsewhere. Progress is shown with ``distributed.progress`` when stderr is a
terminal (``progress=True`` forces it, ``False`` hides it).
"""

from __future__ import annotations

import contextlib
import dataclasses
import glob
import hashlib
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Optional, Sequence, Union

import numpy as np

from . import _native
from .errors import DistributedError, InvalidArgumentError, MissingDependencyError

__all__ = ["Report", "maketx_many", "render_frames", "render_tiles", "sample_table", "main"]

#: Image files ``maketx_many`` picks from a folder.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tga", ".hdr", ".exr")
#: The options of :func:`texkit.maketx`, with their defaults.
MAKETX_OPTIONS = {
    "tile": 64,
    "format": "half",
    "filter": "box",
    "wrap": "repeat",
    "linear": False,
    "compression": "zip",
}
#: The manifest ``maketx_many`` keeps in its output folder.
MANIFEST = "texkit-manifest.json"
#: Seconds to wait for a scheduler given by address.
CONNECT_TIMEOUT = 10
#: A scene file's frame size where it sets none (``[output]`` defaults).
DEFAULT_SIZE = (512, 512)
#: Tests only: a folder of armed faults (see ``_inject_fault``).
FAULTS_ENV = "TEXKIT_DISTRIBUTED_FAULTS"


def _distributed():
    try:
        import dask  # noqa: F401
        import distributed
    except ImportError as e:
        raise MissingDependencyError(
            "texkit.distributed needs Dask: pip install 'texkit[dask]' "
            f"(dask[distributed,dataframe] and pyarrow; {e})"
        ) from e
    return distributed


@dataclasses.dataclass
class Report:
    """What a distributed run did.

    Attributes:
        done: One dict a task that ran and succeeded (its input, output,
            worker ``pid`` and ``seconds``).
        skipped: One dict an input whose output was already up to date.
        failed: One dict a task that failed after its retries
            (``input``, ``error``: the reason, naming the file).
        tasks: Tasks submitted this run (0 when everything was skipped).
        removed: Files of an earlier run in the output folder that this run
            did not write (``sample_table``'s parts past this table's), removed
            so that the folder holds one table.
    """

    done: list = dataclasses.field(default_factory=list)
    skipped: list = dataclasses.field(default_factory=list)
    failed: list = dataclasses.field(default_factory=list)
    tasks: int = 0
    removed: list = dataclasses.field(default_factory=list)

    @property
    def workers(self) -> set:
        """The PIDs of the worker processes that did the work."""
        return {d["pid"] for d in self.done if "pid" in d}

    @property
    def ok(self) -> bool:
        return not self.failed

    def __str__(self) -> str:
        return (
            f"{len(self.done)} done, {len(self.skipped)} skipped, {len(self.failed)} failed "
            f"({self.tasks} tasks on {len(self.workers)} workers)"
        )


@contextlib.contextmanager
def _client(client, workers: Optional[int] = None, memory_limit: Optional[str] = None, threads: Optional[int] = None):
    """The client to use, and the cluster started for it when there is none."""
    distributed = _distributed()
    if client is not None and not isinstance(client, str):
        yield client
        return
    if isinstance(client, str):
        try:
            c = distributed.Client(client, timeout=f"{CONNECT_TIMEOUT}s")
        except (OSError, TimeoutError) as e:
            raise DistributedError(
                f"cannot reach the Dask scheduler at {client} within {CONNECT_TIMEOUT} s: {e}"
            ) from e
        try:
            yield c
        finally:
            c.close()
        return
    cores = os.cpu_count() or 1
    n = int(workers or cores)
    if n < 1:
        raise InvalidArgumentError(f"workers = {workers}; expected at least 1")
    if threads is not None and int(threads) < 1:
        raise InvalidArgumentError(f"threads = {threads}; expected at least 1")
    cluster = distributed.LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        memory_limit=memory_limit or "auto",
        env={"RAYON_NUM_THREADS": str(threads or max(1, cores // n))},
    )
    try:
        with distributed.Client(cluster) as c:
            yield c
    finally:
        cluster.close()


def _show(futures, progress: Optional[bool]) -> None:
    if progress is None:
        progress = sys.stderr.isatty()
    if progress:
        _distributed().progress(futures)


def _gather(futures, labels: Sequence[str]):
    """(label, result or None, error message or None) for each future, in
    order. ``result()`` a future at a time: a result lost with its worker
    is computed again rather than reported as a failure."""
    out = []
    for label, f in zip(labels, futures):
        try:
            out.append((label, f.result(), None))
        except Exception as e:  # the task's own error, after its retries
            out.append((label, None, f"{type(e).__name__}: {e}"))
    return out


def _inject_fault(key: str) -> None:
    """Tests only (:data:`FAULTS_ENV`): the first attempt of a task whose
    key is armed (a file ``<sha1 of key>.fail`` in that folder) fails."""
    folder = os.environ.get(FAULTS_ENV)
    if not folder:
        return
    try:
        # One attempt, in whichever process, removes it.
        os.remove(Path(folder) / (hashlib.sha1(key.encode()).hexdigest() + ".fail"))
    except FileNotFoundError:
        return
    raise RuntimeError(f"injected fault for {key} (first attempt)")


# -- maketx over a texture library ------------------------------------------


def _inputs(inputs) -> list:
    """The files named by a folder, a glob pattern or a list of paths."""
    if isinstance(inputs, (str, os.PathLike)):
        p = os.fspath(inputs)
        if os.path.isdir(p):
            files = [
                os.path.join(p, f)
                for f in os.listdir(p)
                if f.lower().endswith(IMAGE_SUFFIXES) and os.path.isfile(os.path.join(p, f))
            ]
        elif any(c in p for c in "*?["):
            files = glob.glob(p, recursive=True)
        else:
            files = [p]
    else:
        files = [os.fspath(f) for f in inputs]
    return sorted(os.path.abspath(f) for f in files)


def _sha1_of_file(path: str) -> str:
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _maketx_task(input: str, output: str, options: dict) -> dict:
    """One file through maketx on a worker (the output renamed into place)."""
    import texkit

    _worker_budget()
    _inject_fault(output)
    started = time.perf_counter()
    st = os.stat(input)
    info = texkit.maketx(input, output, **options)
    return {
        "input": input,
        "output": output,
        "size": st.st_size,
        "mtime_ns": st.st_mtime_ns,
        "sha1": _sha1_of_file(input),
        "output_size": os.path.getsize(output),
        "levels": info["levels"],
        "pid": os.getpid(),
        "seconds": time.perf_counter() - started,
    }


def _read_manifest(out_dir: str) -> dict:
    try:
        with open(os.path.join(out_dir, MANIFEST), encoding="utf-8") as f:
            data = json.load(f)
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def _write_manifest(out_dir: str, entries: dict) -> None:
    path = os.path.join(out_dir, MANIFEST)
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(entries, f, indent=1, sort_keys=True)
    os.replace(tmp, path)


def _up_to_date(entry: Optional[dict], input: str, output: str, options: dict) -> bool:
    """Whether the manifest says `output` was made from `input` as it is now."""
    if not entry or entry.get("input") != input or entry.get("options") != options:
        return False
    try:
        st, out = os.stat(input), os.stat(output)
    except OSError:
        return False
    if out.st_size != entry.get("output_size") or st.st_size != entry.get("size"):
        return False
    if st.st_mtime_ns == entry.get("mtime_ns"):
        return True
    # Touched but maybe unchanged: the content hash decides.
    if _sha1_of_file(input) == entry.get("sha1"):
        entry["mtime_ns"] = st.st_mtime_ns
        return True
    return False


def maketx_many(
    inputs: Union[str, "os.PathLike[str]", Iterable],
    out_dir: Union[str, "os.PathLike[str]"],
    *,
    client=None,
    workers: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
    **maketx_options: Any,
) -> Report:
    """:func:`texkit.maketx` for every file of a texture library, one task a
    file (``retries=2``). ``OUT_DIR/<name>.exr`` for each input
    ``<name>.<ext>``; each is written under a temporary name and renamed.

    A manifest, ``OUT_DIR/texkit-manifest.json``, records each output's
    input (path, size, modification time, SHA-1 of its bytes) and options;
    a later run skips an input whose output is recorded with the same
    input and options (an input whose time changed but whose bytes did not
    is skipped too). Run one ``maketx_many`` at a time on a folder.

    Args:
        inputs: A folder (its PNG, JPEG, TGA, HDR and EXR files), a glob
            pattern, or a list of paths.
        out_dir: Where the tiled files go (created if missing).
        client: See the module notes.
        workers: Workers of the LocalCluster started when ``client`` is None.
        threads: texkit threads in each of its workers (default: cores / workers).
        progress: Show a progress bar (default: when stderr is a terminal).
        **maketx_options: :func:`texkit.maketx`'s keywords (tile, format,
            filter, wrap, linear, compression).

    Returns:
        A :class:`Report`; a missing or unreadable input is a failure with
        its path and reason, and the other inputs still complete.
    """
    _distributed()
    unknown = sorted(set(maketx_options) - set(MAKETX_OPTIONS))
    if unknown:
        raise InvalidArgumentError(
            f"unknown maketx option(s) {', '.join(unknown)}; expected some of {', '.join(MAKETX_OPTIONS)}"
        )
    options = {**MAKETX_OPTIONS, **maketx_options}
    out_dir = os.path.abspath(os.fspath(out_dir))
    files = _inputs(inputs)
    outputs = {}
    for f in files:
        name = Path(f).stem + ".exr"
        if name in outputs:
            raise InvalidArgumentError(f"{outputs[name]} and {f} would both write {name}; rename one")
        outputs[name] = f
    os.makedirs(out_dir, exist_ok=True)
    manifest = _read_manifest(out_dir)
    report = Report()
    todo = []
    for name, f in outputs.items():
        out = os.path.join(out_dir, name)
        if _up_to_date(manifest.get(name), f, out, options):
            report.skipped.append({"input": f, "output": out})
        else:
            todo.append((f, out))
    if todo:
        with _client(client, workers, threads=threads) as c:
            futures = [
                c.submit(_maketx_task, f, out, options, retries=2, pure=False)
                for f, out in todo
            ]
            report.tasks = len(futures)
            _show(futures, progress)
            for (f, out), (_, result, error) in zip(todo, _gather(futures, [f for f, _ in todo])):
                if error is None:
                    report.done.append(result)
                    manifest[Path(out).name] = {
                        k: result[k] for k in ("input", "size", "mtime_ns", "sha1", "output_size")
                    } | {"options": options}
                else:
                    report.failed.append({"input": f, "output": out, "error": error})
        _sweep_temporaries(out_dir, [Path(out).name for _, out in todo])
        _write_manifest(out_dir, manifest)
    return report


def _sweep_temporaries(folder: str, names: Iterable[str]) -> None:
    """Removes what killed tasks left of their outputs (``.NAME.tmp-PID``)."""
    for name in names:
        for stale in glob.glob(os.path.join(glob.escape(folder), f".{glob.escape(name)}.tmp-*")):
            with contextlib.suppress(OSError):
                os.remove(stale)


# -- frames and tiles of renders ----------------------------------------------


def _scene_dict(scene) -> tuple:
    """(scene dict, folder its relative paths are relative to)."""
    if isinstance(scene, dict):
        return scene, os.getcwd()
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib

    path = os.fspath(scene)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError as e:
        from .errors import TexkitFileNotFoundError

        raise TexkitFileNotFoundError(f"{path}: no such scene file") from e
    except tomllib.TOMLDecodeError as e:
        from .errors import SceneError

        raise SceneError(f"{path}: invalid scene: {e}") from e
    return data, os.path.dirname(os.path.abspath(path))


def _merged(base: dict, overrides: dict) -> dict:
    """`base` with `overrides` laid over it: tables merge key by key, other
    values (lists included) are replaced."""
    out = dict(base)
    for k, v in overrides.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merged(out[k], v)
        else:
            out[k] = v
    return out


def _render_task(text: str, base: str, aov: str, window, out: Optional[str], key: str):
    """One render (a frame, or a window of one) on a worker."""
    import texkit

    _worker_budget()
    _inject_fault(key)
    img = _native.render_toml(text, base, aov, None, None, None, window)
    if out is None:
        return img, os.getpid()
    texkit.save_image(out, img)
    return out, os.getpid()


def render_frames(
    scene,
    frames: Sequence[dict],
    out_pattern: str,
    *,
    aov: str = "color",
    client=None,
    workers: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
) -> Report:
    """Renders one frame a task: the scene with each frame's overrides.

    Args:
        scene: A scene file's path or a scene dict (as :func:`texkit.render`).
        frames: One dict a frame, laid over the scene: tables merge key by
            key, other values replace, e.g.
            ``{"camera": {"position": [0, 1, 5]}}``.
        out_pattern: Each frame's file, ``str.format``-ed with the frame's
            index (``"frame_{:04d}.png"`` or ``"{frame}.exr"``).
        aov: color, uv, depth or normal.

    Returns:
        A :class:`Report`, ``done`` in frame order with each ``output``.
    """
    from ._toml import dumps

    _distributed()
    if out_pattern.format(0, frame=0) == out_pattern.format(1, frame=1):
        raise InvalidArgumentError(
            f"out_pattern {out_pattern!r} names one file for every frame; put {{}} or {{frame}} in it, "
            "e.g. frame_{:04d}.png"
        )
    data, base = _scene_dict(scene)
    texts = [dumps(_merged(data, f)) for f in frames]
    outs = [os.path.abspath(out_pattern.format(i, frame=i)) for i in range(len(frames))]
    report = Report()
    with _client(client, workers, threads=threads) as c:
        futures = [
            c.submit(_render_task, t, base, aov, None, o, o, retries=2, pure=False)
            for t, o in zip(texts, outs)
        ]
        report.tasks = len(futures)
        _show(futures, progress)
        for i, (o, result, error) in enumerate(_gather(futures, outs)):
            if error is None:
                report.done.append({"frame": i, "output": result[0], "pid": result[1]})
            else:
                report.failed.append({"frame": i, "output": o, "error": error})
    return report


def render_tiles(
    scene,
    tiles: Sequence[int] = (2, 2),
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    *,
    aov: str = "color",
    client=None,
    workers: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
) -> np.ndarray:
    """Renders one frame as ``nx`` x ``ny`` tiles, one task a tile, and puts
    them together: each tile renders its own window of the frame with the
    same sample positions, so the result equals :func:`texkit.render` of the
    scene exactly.

    Args:
        scene: A scene file's path or a scene dict.
        tiles: ``(nx, ny)``: tiles across and down.
        out: Also write the frame here (``.png`` or ``.exr``).

    Returns:
        The frame, (H, W, 4) float32, linear light.
    """
    import texkit
    from ._toml import dumps

    _distributed()
    nx, ny = (int(t) for t in tiles)
    data, base = _scene_dict(scene)
    output = data.get("output", {})
    w = int(output.get("width", DEFAULT_SIZE[0]))
    h = int(output.get("height", DEFAULT_SIZE[1]))
    if not (1 <= nx <= w and 1 <= ny <= h):
        raise InvalidArgumentError(f"tiles = ({nx}, {ny}); expected 1 to {w} across and 1 to {h} down")
    xs = [w * i // nx for i in range(nx + 1)]
    ys = [h * j // ny for j in range(ny + 1)]
    windows = [(xs[i], ys[j], xs[i + 1], ys[j + 1]) for j in range(ny) for i in range(nx)]
    text = dumps(data)
    frame = np.zeros((h, w, 4), np.float32)
    with _client(client, workers, threads=threads) as c:
        futures = [
            c.submit(_render_task, text, base, aov, win, None, f"tile-{win}", retries=2, pure=False)
            for win in windows
        ]
        _show(futures, progress)
        for win, (_, result, error) in zip(windows, _gather(futures, [str(w) for w in windows])):
            if error is not None:
                raise DistributedError(f"tile {win} failed: {error}")
            x0, y0, x1, y1 = win
            frame[y0:y1, x0:x1] = result[0]
    if out is not None:
        texkit.save_image(out, frame)
    return frame


# -- lookups of a Parquet table ------------------------------------------------

#: Per worker process: textures by (path, size, mtime), loaded once.
_TEXTURES: dict = {}
_SYSTEM = None


#: The worker's memory_limit last made this process's budget.
_BUDGET = None


def _worker_budget() -> Optional[int]:
    """The Dask worker's ``memory_limit`` as this process's texkit budget
    (set once a process; None outside a worker or without a limit)."""
    global _BUDGET
    try:
        from distributed import get_worker

        worker = get_worker()
        # `memory_manager.memory_limit` (older releases: `memory_limit`).
        limit = getattr(getattr(worker, "memory_manager", None), "memory_limit", None)
        limit = int(limit if limit is not None else getattr(worker, "memory_limit", 0) or 0)
    except (ImportError, ValueError, TypeError):
        return None
    if limit <= 0:
        return None
    if _BUDGET != limit:
        _native.set_memory_budget(max(limit, 16 << 20))
        _BUDGET = limit
    return limit


def _texture(path: str, cache_mb: float):
    """`path` as a texture, once per worker process: a tiled file through
    one tile cache a process, whose budget is at most half the worker's
    memory_limit."""
    global _SYSTEM
    import texkit

    limit = _worker_budget()
    if limit is not None:
        cache_mb = min(cache_mb, limit / 2 / (1 << 20))

    st = os.stat(path)
    key = (path, st.st_size, st.st_mtime_ns)
    tex = _TEXTURES.get(key)
    if tex is None:
        if _native.is_tiled(path):
            # Tiled files (single-level ones too, through a tiled copy)
            # through the tile cache; untiled images in memory, where
            # lookups are fastest and the decode is checked against the
            # worker's budget.
            if _SYSTEM is None:
                _SYSTEM = texkit.TextureSystem(max_memory_mb=cache_mb)
            tex = _SYSTEM.texture(path)
        else:
            tex = texkit.Texture.load(path)
        _TEXTURES.clear()  # a worker keeps the texture of the table it is on
        _TEXTURES[key] = tex
    return tex


def _sample_partition(df, path, uv, derivatives, filter, wrap, options, cache_mb):
    """One partition's lookups: its columns, then r, g, b, a (float32)."""
    tex = _texture(path, cache_mb)
    coords = df[list(uv)].to_numpy(np.float32)
    dx = dy = None
    if derivatives is not None:
        d = df[list(derivatives)].to_numpy(np.float32)
        dx, dy = np.ascontiguousarray(d[:, :2]), np.ascontiguousarray(d[:, 2:])
    rgba = tex.sample(np.ascontiguousarray(coords), dx, dy, filter=filter, wrap=wrap, **options)
    return df.assign(**{c: rgba[:, i] for i, c in enumerate("rgba")})


def _write_partition(df, path: str, key: str, compression) -> tuple:
    """One sampled partition to its file (renamed into place)."""
    _inject_fault(key)
    tmp = os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.tmp-{os.getpid()}")
    # Float columns gain nothing from dictionary encoding, which costs 3x
    # the write time on them.
    df.to_parquet(tmp, index=False, compression=compression, use_dictionary=False)
    os.replace(tmp, path)
    return len(df), os.getpid()


def sample_table(
    texture_path: Union[str, "os.PathLike[str]"],
    table: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    uv: Sequence[str] = ("u", "v"),
    derivatives: Optional[Sequence[str]] = None,
    filter: str = "trilinear",
    wrap: Optional[str] = None,
    compression: Optional[str] = "snappy",
    cache_mb: float = 512,
    client=None,
    workers: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[bool] = None,
    **sample_options: Any,
) -> Report:
    """Lookups of every row of a Parquet table, one task a partition.

    The table is read with ``dask.dataframe.read_parquet`` (one partition a
    file); each partition goes through :meth:`texkit.Texture.sample` (the
    batch kernel, GIL released) on a worker, which opens the texture once
    per process (a tiled file through a tile cache of ``cache_mb``), and is
    written to ``OUT/part.NNNNNN.parquet`` with the partition's columns
    followed by float32 ``r``, ``g``, ``b``, ``a`` (linear light): the row
    order and the partitioning are the input's. NaN uv give the border
    colour, as ``Texture.sample`` does.

    Args:
        texture_path: The texture (any file :meth:`texkit.Texture.load`
            reads, or a tiled file from ``maketx``).
        table: A Parquet file or folder of them.
        out: The output folder (created if missing).
        uv: The columns of u and v.
        derivatives: Four columns (du/dx, dv/dx, du/dy, dv/dy), or None:
            point footprints, which every filter reads on level 0 (as
            ``Texture.sample`` without derivatives).
        filter, wrap, **sample_options: As :meth:`texkit.Texture.sample`
            (wrap None: the texture's own).
        compression: The output's Parquet compression (None: none).

    Returns:
        A :class:`Report`: ``done`` has each partition's ``rows``; a
        partition that cannot be read fails with its file and reason, and
        the others complete.
    """
    _distributed()
    import dask
    import dask.dataframe as dd

    uv = tuple(uv)
    if len(uv) != 2:
        raise InvalidArgumentError(f"uv = {uv}; expected the names of the u and v columns")
    if derivatives is not None:
        derivatives = tuple(derivatives)
        if len(derivatives) != 4:
            raise InvalidArgumentError(
                f"derivatives = {derivatives}; expected four columns: du/dx, dv/dx, du/dy, dv/dy"
            )
    texture_path = os.path.abspath(os.fspath(texture_path))
    if not os.path.isfile(texture_path):
        from .errors import TexkitFileNotFoundError

        raise TexkitFileNotFoundError(f"{texture_path}: no such texture file")
    table = os.fspath(table)
    files = sorted(glob.glob(os.path.join(glob.escape(table), "*.parquet"))) if os.path.isdir(table) else [table]
    if not files:
        raise InvalidArgumentError(f"{table}: no .parquet files")
    ddf = dd.read_parquet(files, split_row_groups=False)
    columns = list(ddf.columns)
    missing = [c for c in uv + (derivatives or ()) if c not in columns]
    if missing:
        raise InvalidArgumentError(
            f"{table}: no column(s) {', '.join(missing)}; it has {', '.join(map(str, columns)) or 'none'}"
        )
    clash = [c for c in "rgba" if c in columns]
    if clash:
        raise InvalidArgumentError(f"{table}: it already has column(s) {', '.join(clash)}, which the output adds")
    out = os.path.abspath(os.fspath(out))
    os.makedirs(out, exist_ok=True)
    meta = ddf._meta.copy()
    for c in "rgba":
        meta[c] = np.zeros(0, np.float32)
    sampled = ddf.map_partitions(
        _sample_partition, texture_path, uv, derivatives, filter, wrap, sample_options, cache_mb, meta=meta
    )
    parts = sampled.to_delayed()
    names = [os.path.join(out, f"part.{i:06d}.parquet") for i in range(len(parts))]
    if len(parts) != len(files):
        raise DistributedError(f"{table}: {len(files)} files read as {len(parts)} partitions")
    writes = [
        dask.delayed(_write_partition, pure=False)(p, name, name, compression) for p, name in zip(parts, names)
    ]
    report = Report()
    with _client(client, workers, threads=threads) as c:
        futures = c.compute(writes, retries=2)
        report.tasks = len(futures)
        _show(futures, progress)
        for (src, name), (_, result, error) in zip(zip(files, names), _gather(futures, names)):
            if error is None:
                report.done.append({"input": src, "output": name, "rows": result[0], "pid": result[1]})
            else:
                report.failed.append({"input": src, "output": name, "error": f"{src}: {error}"})
    _sweep_temporaries(out, [os.path.basename(n) for n in names])
    # Parts of an earlier, longer table would be read as rows of this one.
    for stale in sorted(set(glob.glob(os.path.join(glob.escape(out), "part.*.parquet"))) - set(names)):
        try:
            os.remove(stale)
            report.removed.append(stale)
        except FileNotFoundError:
            pass
    return report


# -- the command line (`texkit batch ...` runs this: texkit/_batch.py) ------


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m texkit.distributed maketx|render|sample ...``, which
    ``texkit batch`` runs (its parser is texkit/_batch.py)."""
    from ._batch import main as run

    return run(argv)


if __name__ == "__main__":
    sys.exit(main())
