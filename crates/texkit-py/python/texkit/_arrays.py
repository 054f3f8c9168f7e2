"""Shape and dtype checks shared by the public functions."""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from .errors import ShapeError


def rows(a, width: int, dtype, name: str) -> tuple[np.ndarray, tuple]:
    """``a`` of shape (..., width) as a contiguous (n, width) array of
    ``dtype``, and the leading shape to restore."""
    arr = np.asarray(a)
    if arr.ndim < 1 or arr.shape[-1] != width:
        raise ShapeError(f"{name} must have shape (..., {width}); got {arr.shape}")
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ShapeError(f"{name} must hold numbers; got dtype {arr.dtype}")
    lead = arr.shape[:-1]
    return np.ascontiguousarray(arr.reshape(-1, width), dtype=dtype), lead


def optional_rows(a, width: int, dtype, name: str, lead: Sequence[int]) -> Optional[np.ndarray]:
    if a is None:
        return None
    out, l = rows(a, width, dtype, name)
    if tuple(l) != tuple(lead):
        raise ShapeError(f"{name} must have shape {tuple(lead) + (width,)}; got {np.shape(a)}")
    return out


def rgba_image(a, name: str = "image") -> np.ndarray:
    """An (H, W, C) array, C in 1..4, as contiguous float32 (H, W, 4):
    grey replicated, a missing alpha set to 1."""
    arr = np.asarray(a)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if arr.ndim != 3 or not 1 <= arr.shape[2] <= 4:
        raise ShapeError(f"{name} must have shape (H, W) or (H, W, C) with C of 1 to 4; got {arr.shape}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ShapeError(f"{name} must have at least one texel; got {arr.shape}")
    return expand(arr).astype(np.float32, copy=False)


def expand(arr: np.ndarray) -> np.ndarray:
    """(H, W, C) to (H, W, 4) in the array's dtype; alpha 1 (or 255)."""
    c = arr.shape[2]
    one = 255 if arr.dtype == np.uint8 else 1.0
    if c == 4:
        return np.ascontiguousarray(arr)
    h, w = arr.shape[:2]
    out = np.empty((h, w, 4), dtype=arr.dtype)
    if c in (1, 2):
        out[..., 0:3] = arr[..., 0:1]
        out[..., 3] = arr[..., 1] if c == 2 else one
    else:
        out[..., 0:3] = arr
        out[..., 3] = one
    return out
