"""texkit: a texturing engine on the CPU, on numpy arrays.

Textures are filtered in linear light; arrays are H x W x C float32 unless
said otherwise. The main entry points:

- :class:`Texture`: a mip-mapped texture and its batch lookups
  (nearest, bilinear, trilinear, aniso, ewa, sat, convolve);
- :func:`texture`: nvdiffrast's ``dr.texture()`` on the CPU, and
  :func:`texture_grad` its deterministic backward pass
  (:mod:`texkit.torch` and :mod:`texkit.jax` wrap both for autograd);
- :func:`render` and :func:`compare`: the scanline renderer on a scene file
  or dict, and the filter / surface-detail comparison;
- :func:`maketx`: a tiled, mip-mapped texture file for the tile cache
  (:class:`TextureSystem`); :mod:`texkit.distributed` runs maketx, renders
  and lookups over a Dask cluster (``pip install 'texkit[dask]'``);
- :mod:`texkit.noise` (Perlin noise, solid textures), :mod:`texkit.envmap`
  (environment maps) and :class:`SummedAreaTable`.

Every error is a :class:`TexkitError` (see :mod:`texkit.errors`).
"""

from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import _native
from ._arrays import expand, optional_rows, rgba_image, rows
from ._nv import TextureMip, texture, texture_construct_mip
from ._grad import TextureGrad, texture_grad
from .errors import *  # noqa: F401,F403
from .errors import NATIVE_KINDS, InvalidArgumentError, SceneError, ShapeError, TexkitError
from . import envmap, noise  # noqa: E402

_native._set_errors(NATIVE_KINDS)

__version__ = "0.1.0"
__all__ = [
    "build_info",
    "set_threads",
    "set_memory_budget",
    "load_image",
    "save_image",
    "Texture",
    "SummedAreaTable",
    "TextureSystem",
    "texture",
    "texture_construct_mip",
    "texture_grad",
    "TextureGrad",
    "TextureMip",
    "render",
    "compare",
    "maketx",
    "noise",
    "envmap",
    "TexkitError",
]

def build_info() -> dict:
    """The native library's version, the lookup path in use (``simd``:
    ``avx2+fma``, or ``portable (TEXKIT_SIMD=off)``) and its worker
    threads. Bug reports need it.

    Raises:
        InvalidArgumentError: ``TEXKIT_SIMD`` holds a value other than
            ``auto`` or ``off``.
    """
    info = dict(_native.build_info())
    info["threads"] = int(info["threads"])
    return info


def set_memory_budget(nbytes: int) -> None:
    """Sets this process's memory budget: work estimated to need more is
    refused before it starts (what ``texkit --max-memory`` sets). By default
    it is the least of 8 GiB and what the process may really use (its
    address-space and cgroup limits, the machine's available memory);
    :func:`build_info` says which.

    Raises:
        InvalidArgumentError: ``nbytes`` is below 16 MiB.
    """
    _native.set_memory_budget(int(nbytes))


def set_threads(n: Optional[int]) -> None:
    """Sets the worker threads of every later texkit call in this process
    (None: back to one per core, or ``RAYON_NUM_THREADS``). It is the pool
    that ``texkit --threads`` sets for the command line; ``threads=`` on
    :func:`render`, :func:`compare`, :func:`maketx` and
    :meth:`Texture.sample` overrides it for one call.

    Raises:
        InvalidArgumentError: ``n`` is not 1 to the machine's limit
            (4 threads a core, 256 in all).
    """
    _native.set_threads(_threads(n))


def _threads(n) -> Optional[int]:
    if n is None:
        return None
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) < 1:
        raise InvalidArgumentError(f"threads must be a whole number of at least 1 (or None); got {n!r}")
    return int(n)


FILTERS = ("nearest", "bilinear", "trilinear", "aniso", "ewa", "sat", "convolve")
WRAPS = ("repeat", "clamp", "mirror", "border")


class Texture:
    """A mip-mapped 2D texture (box-filtered pyramid, linear light).

    Build one with :meth:`load` or :meth:`from_array`; sample it with
    :meth:`sample`. Texel (i, j) is column i, row j from the top, centred at
    uv ((i + 0.5) / W, (j + 0.5) / H). Lookups release the GIL, so several
    Python threads may sample at once.
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_native.Texture"):
        if not isinstance(native, _native.Texture):
            # The first thing a numpy user tries; say what to call instead.
            raise InvalidArgumentError(
                f"Texture() takes no {type(native).__name__}; build one with "
                "Texture.from_array(a) for an array or Texture.load(path) for a file"
            )
        self._native = native

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"], srgb: bool = True) -> "Texture":
        """Reads an image file (PNG, JPEG, TGA, HDR, EXR).

        Args:
            path: The file.
            srgb: Decode 8-bit colour channels from sRGB (False for data
                such as heights and normals). HDR and EXR are linear.

        Returns:
            The texture.
        """
        return cls(_native.Texture.load(os.fspath(path), bool(srgb)))

    @classmethod
    def from_array(cls, a: np.ndarray, srgb: Optional[bool] = None) -> "Texture":
        """A texture from an (H, W) or (H, W, C) array, C of 1 to 4.

        Args:
            a: uint8 (0-255) or float32/float64 (linear light) texels; one
                channel is grey, two grey and alpha, three RGB (alpha 1).
            srgb: Whether uint8 colour channels are sRGB-encoded (default
                True for uint8; floats are always linear).

        Returns:
            The texture.
        """
        arr = np.asarray(a)
        if arr.dtype == np.uint8:
            if arr.ndim == 2:
                arr = arr[:, :, None]
            if arr.ndim != 3 or not 1 <= arr.shape[2] <= 4 or 0 in arr.shape[:2]:
                raise ShapeError(f"a texture must have shape (H, W) or (H, W, C), C of 1 to 4; got {np.shape(a)}")
            return cls(_native.Texture.from_rgba8(expand(arr), True if srgb is None else bool(srgb)))
        if srgb:
            raise ShapeError("srgb=True is for uint8 arrays; float arrays are linear light")
        if not np.issubdtype(arr.dtype, np.floating):
            raise ShapeError(f"a texture must be uint8 or float; got dtype {arr.dtype}")
        return cls(_native.Texture.from_float(rgba_image(arr, "a texture")))

    @property
    def width(self) -> int:
        """Texels on a row of level 0."""
        return self._native.width

    @property
    def height(self) -> int:
        """Rows of level 0."""
        return self._native.height

    def levels(self) -> list:
        """Every level of the pyramid, level 0 first, as (h, w, 4) float32
        arrays in linear light."""
        return [self._native.level(k) for k in range(self._native.level_count())]

    def sample(
        self,
        uv,
        duv_dx=None,
        duv_dy=None,
        filter: str = "trilinear",
        wrap: Optional[str] = "repeat",
        lod: str = "component",
        max_aniso: int = 16,
        border: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
        out: Optional[np.ndarray] = None,
        threads: Optional[int] = None,
        dtype: Optional[str] = None,
    ) -> np.ndarray:
        """Filtered lookups, in one parallel batch with the GIL released.

        Args:
            uv: Texture coordinates, shape (..., 2).
            duv_dx: (du/dx, dv/dx) per lookup, shape (..., 2): the pixel
                footprint's first axis, in uv units. None is a point
                lookup: a footprint of zero, so every filter reads level 0
                (trilinear, aniso and ewa then equal bilinear; the CLI's
                ``texkit sample`` asks for the derivative columns instead).
            duv_dy: (du/dy, dv/dy), the second axis.
            filter: nearest, bilinear, trilinear, aniso, ewa, sat or convolve.
            wrap: repeat, clamp, mirror or border; None keeps the texture's
                own (a tiled file's, from its metadata).
            lod: component (the largest derivative component, as llvmpipe; the
                default), axis (OpenGL's exact rule), diagonal (the seed's
                Figure 24) or major (the footprint's major singular value,
                as nvdiffrast).
            max_aniso: Largest axis ratio aniso and ewa follow (1 to 64).
            border: The border colour (linear RGBA) for wrap="border" and
                non-finite uv.
            out: A C-contiguous float32 or uint8 array of shape (..., 4) to
                write the results into (numpy's convention: it spares a new
                array, and its page faults, on every call). It is returned.
            threads: Worker threads for this call (default: :func:`set_threads`'s).
            dtype: "float32" (the default) or "uint8", when no ``out`` is
                given. 8-bit results, as ``cv2.remap`` returns them, are the
                float filter's rounded in the texture's own encoding: an
                8-bit sRGB texture's colour is encoded back to sRGB, alpha
                and linear textures stay linear (every value the exact
                result rounded).

        Returns:
            RGBA, shape (..., 4): float32 in linear light, or uint8 in the
            texture's encoding.
        """
        uv2, lead = rows(uv, 2, np.float32, "uv")
        dx = optional_rows(duv_dx, 2, np.float32, "duv_dx", lead)
        dy = optional_rows(duv_dy, 2, np.float32, "duv_dy", lead)
        options = f"{filter},lod={lod},max_aniso={int(max_aniso)}"
        colours = [float(c) for c in border]
        want = tuple(lead) + (4,)
        if dtype is not None:
            if dtype not in ("float32", "uint8"):
                raise InvalidArgumentError(f"dtype '{dtype}' is not known; expected one of: float32, uint8")
            if out is not None and out.dtype != np.dtype(dtype):
                raise ShapeError(f"out is {out.dtype} but dtype is {dtype}; give one of them")
        if out is None and dtype == "uint8":
            out = np.empty(want, np.uint8)
        if out is None:
            res = self._native.sample(uv2, dx, dy, options, wrap, colours, None, None, _threads(threads))
            return res.reshape(want)
        if not isinstance(out, np.ndarray) or out.dtype not in (np.float32, np.uint8) or out.shape != want \
                or not out.flags.c_contiguous or not out.flags.writeable:
            got = f"{out.dtype} {out.shape}" if isinstance(out, np.ndarray) else type(out).__name__
            raise ShapeError(f"out must be a writeable C-contiguous float32 or uint8 array of shape {want}; got {got}")
        if out.dtype == np.uint8:
            self._native.sample_u8(uv2, dx, dy, options, wrap, colours, out.reshape(-1, 4), _threads(threads))
        else:
            self._native.sample(uv2, dx, dy, options, wrap, colours, out.reshape(-1, 4), None, _threads(threads))
        return out

    def __repr__(self) -> str:
        return f"Texture({self.width} x {self.height}, {self._native.level_count()} levels)"


class TextureSystem:
    """A tile cache: opens tiled, mip-mapped files (made by ``texkit maketx``)
    by name and keeps only the tiles lookups touch, under a memory budget,
    as OpenImageIO's TextureSystem does.

    Lookups give the same results as an in-memory :class:`Texture` of the
    same texels. A file that changes on disk (size or modification time) is
    read again. An untiled image (PNG, JPEG, scan-line EXR, ...) is read
    through a tiled copy made once, in ``tx_dir``: its lookups equal
    ``Texture.load(path)``'s to 1e-6 (see docs/ARCHITECTURE.md, the tile
    cache's section).

    Args:
        max_memory_mb: Budget of decoded tiles, in MB (default 1024). Below
            four tiles a thread is refused, naming the minimum.
        max_open_files: File handles kept open (default 100).
        on_missing: "error" (an unreadable tile raises) or "border" (its
            texels read as the border colour, and are counted).
        tx_dir: Folder of untiled images' tiled copies (default
            ``$TEXKIT_TX_CACHE``, else ``~/.cache/texkit/tx``).
    """

    __slots__ = ("_native",)

    def __init__(
        self,
        max_memory_mb: float = 1024,
        max_open_files: int = 100,
        on_missing: str = "error",
        tx_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
    ):
        tx = None if tx_dir is None else os.fspath(tx_dir)
        self._native = _native.TextureSystem(float(max_memory_mb), int(max_open_files), str(on_missing), tx)

    def texture(self, path: Union[str, "os.PathLike[str]"]) -> Texture:
        """The texture at ``path``, read through this cache."""
        return Texture(self._native.open(os.fspath(path)))

    def sample(
        self,
        path: Union[str, "os.PathLike[str]"],
        uv,
        duv_dx=None,
        duv_dy=None,
        filter: str = "trilinear",
        wrap: Optional[str] = None,
        **options,
    ) -> np.ndarray:
        """Filtered lookups of the file at ``path``: the arguments of
        :meth:`Texture.sample`, except that ``wrap`` defaults to the file's
        own wrap modes. ``filter="sat"`` is refused (it needs all of level 0
        in memory)."""
        return self.texture(path).sample(uv, duv_dx, duv_dy, filter=filter, wrap=wrap, **options)

    def stats(self) -> dict:
        """What the cache has done: tiles_read, bytes_read, hits, misses,
        hit_rate, micro_hits, redundant_tiles, redundant_bytes, evictions,
        failed_tiles, cache_bytes, peak_cache_bytes, index_bytes,
        budget_bytes, files, open_files, peak_open_files, file_opens,
        io_seconds, untiled_images, untiled_converted."""
        return {k: (v if k in ("hit_rate", "io_seconds") else int(v)) for k, v in self._native.stats()}

    def invalidate(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Forgets ``path``: its tiles are dropped; the next lookup reads it again."""
        self._native.invalidate(os.fspath(path))

    def clear(self) -> None:
        """Drops every tile and zeroes the statistics."""
        self._native.clear()

    def __repr__(self) -> str:
        s = self.stats()
        return f"TextureSystem({s['budget_bytes'] / 2**20:.1f} MB, {s['files']} files, {s['cache_bytes'] / 2**20:.1f} MB cached)"


class SummedAreaTable:
    """Crow's summed-area table of an image: the mean over any box in
    constant time, exact for every wrap mode (f64 after subtracting the
    mean)."""

    __slots__ = ("_native",)

    def __init__(self, image: np.ndarray):
        """Args:
            image: (H, W) or (H, W, C) texels, linear.
        """
        self._native = _native.SummedAreaTable(rgba_image(image))

    def box_mean(self, boxes, wrap: str = "clamp") -> np.ndarray:
        """Means over boxes.

        Args:
            boxes: (..., 4) as x0, y0, x1, y1 in texels (texel i covers
                [i, i + 1]).
            wrap: repeat, clamp, mirror or border (outside is zero).

        Returns:
            (..., 4) float32 RGBA means.
        """
        b, lead = rows(boxes, 4, np.float64, "boxes")
        return self._native.box_mean(b, wrap).reshape(tuple(lead) + (4,))


def load_image(path: Union[str, "os.PathLike[str]"], srgb: bool = True) -> np.ndarray:
    """Reads an image file (PNG, JPEG, TGA, HDR, EXR).

    Args:
        path: The file.
        srgb: Decode 8-bit colour channels from sRGB (False for data).

    Returns:
        (H, W, 4) float32 in linear light.
    """
    return _native.load_image(os.fspath(path), bool(srgb))


def save_image(path: Union[str, "os.PathLike[str]"], image: np.ndarray) -> None:
    """Writes an image: ``.png`` (8-bit, sRGB-encoded) or ``.exr`` (float,
    linear). The file is written under a temporary name and renamed, so a
    failure leaves what was there.

    Args:
        path: The file.
        image: (H, W) or (H, W, C) linear texels, C of 1 to 4.
    """
    _native.save_image(os.fspath(path), rgba_image(image))


def _scene_text(scene) -> tuple:
    if isinstance(scene, dict):
        from ._toml import dumps

        return dumps(scene), os.getcwd()
    if isinstance(scene, (str, os.PathLike)):
        path = os.fspath(scene)
        try:
            with open(path, encoding="utf-8") as f:
                return f.read(), os.path.dirname(os.path.abspath(path))
        except FileNotFoundError as e:
            from .errors import TexkitFileNotFoundError

            raise TexkitFileNotFoundError(f"{path}: no such scene file") from e
    raise SceneError(f"a scene is a path or a dict with the scene-file schema; got {type(scene).__name__}")


def render(
    scene,
    aov: str = "color",
    width: Optional[int] = None,
    height: Optional[int] = None,
    spp: Optional[int] = None,
    window: Optional[Sequence[int]] = None,
    threads: Optional[int] = None,
    derivatives: Optional[str] = None,
) -> np.ndarray:
    """Renders a scene with the scanline renderer.

    Args:
        scene: A scene file's path, or a dict with the scene-file schema
            (``{"camera": {...}, "objects": [{...}], ...}``; relative paths
            in it are relative to the working directory).
        aov: color, uv, depth, normal or uv_da (du/dX, du/dY, dv/dX, dv/dY:
            exact uv derivatives a pixel, for :func:`texture`'s uv_da).
        width: Overrides ``output.width``.
        height: Overrides ``output.height``.
        spp: Overrides ``output.spp`` (N x N samples a pixel).
        window: ``(x0, y0, x1, y1)``: only pixels x0 .. x1 - 1 of rows
            y0 .. y1 - 1, each exactly as the whole frame has it (a frame
            split into windows and put together again is the frame).
        threads: Worker threads for this call (default: :func:`set_threads`'s).
        derivatives: Overrides ``output.derivatives``: ``"exact"`` (each
            pixel's own screen derivatives, the default) or ``"quad"`` (one
            pair a 2 x 2 quad, coarse differences as GPUs take them).

    Returns:
        (H, W, 4) float32, linear light (the window's size with ``window``).
    """
    text, base = _scene_text(scene)
    if window is not None:
        x0, y0, x1, y1 = (int(v) for v in window)
        if min(x0, y0, x1, y1) < 0:
            raise InvalidArgumentError(f"window {tuple(window)}: coordinates must be at least 0")
        window = (x0, y0, x1, y1)
    return _native.render_toml(text, base, aov, width, height, spp, window, _threads(threads), derivatives)


def maketx(
    input: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    tile: int = 64,
    format: str = "half",
    filter: str = "box",
    wrap: str = "repeat",
    linear: bool = False,
    compression: str = "zip",
    threads: Optional[int] = None,
) -> dict:
    """``texkit maketx``: writes ``out``, a tiled, mip-mapped OpenEXR file of
    the image ``input`` (OpenImageIO's ``maketx`` layout), the input of
    :class:`TextureSystem`. PNG and EXR inputs stream (a band of rows at a
    time); the file is written under a temporary name and renamed.

    Args:
        input: The image (PNG, JPEG, TGA, HDR or EXR).
        out: The tiled file to write.
        tile: Tile side, a power of two from 8 to 4096.
        format: half or float.
        filter: The pyramid's build filter: box, kaiser or lanczos.
        wrap: The wrap mode it is made for: repeat, clamp, mirror or border.
        linear: The input holds data, not sRGB colour.
        compression: zip, piz or none.
        threads: Worker threads for this call (default: :func:`set_threads`'s).

    Returns:
        ``{"width", "height", "levels", "streamed"}``.
    """
    w, h, levels, streamed = _native.maketx(
        os.fspath(input), os.fspath(out), int(tile), format, filter, wrap, bool(linear), compression, _threads(threads)
    )
    return {"width": w, "height": h, "levels": levels, "streamed": streamed}


def compare(
    scene,
    filters: Optional[Union[str, Sequence[str]]] = None,
    details: Optional[Union[str, Sequence[str]]] = None,
    reference_spp: int = 16,
    runs: int = 1,
    threads: Optional[int] = None,
) -> list:
    """The ``texkit compare`` table: each filter (or, with ``details``, each
    surface-detail technique) rendered and measured against a ground truth.

    Args:
        scene: A scene path or dict, as for :func:`render`.
        filters: Filters (a list or comma-separated string); default
            nearest, bilinear, trilinear, aniso, ewa, sat.
        details: Surface-detail techniques instead (bump, normal, horizon,
            parallax, pom, relief), against displaced geometry.
        reference_spp: The reference's N x N sub-pixels.
        runs: Timed renders each; the fastest counts.
        threads: Worker threads for this call (default: :func:`set_threads`'s).

    Returns:
        A list of dicts with ``filter`` (or ``detail``), ``rmse``, ``psnr``,
        ``ssim``, ``ms``, ``mpixels_per_s`` and ``image``.
    """
    join = lambda x: x if x is None or isinstance(x, str) else ",".join(x)  # noqa: E731
    text, base = _scene_text(scene)
    return _native.compare_toml(text, base, join(filters), join(details), int(reference_spp), int(runs), _threads(threads))
