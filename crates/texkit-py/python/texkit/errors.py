"""The exceptions texkit raises. Every error of the Rust library arrives as
one of these; wrong shapes and dtypes are ``ValueError`` subclasses that say
the shape expected and the shape given."""

from __future__ import annotations

__all__ = [
    "TexkitError",
    "TexkitFileNotFoundError",
    "TexkitOSError",
    "ImageError",
    "SizeError",
    "UnknownValueError",
    "InvalidArgumentError",
    "SceneError",
    "FilterError",
    "EnvMapError",
    "ShapeError",
    "MissingDependencyError",
    "InternalError",
    "DistributedError",
]


class TexkitError(Exception):
    """Base class of every texkit error."""


class TexkitFileNotFoundError(TexkitError, FileNotFoundError):
    """A file texkit was asked to read does not exist."""


class TexkitOSError(TexkitError, OSError):
    """A file could not be read, written or renamed."""


class ImageError(TexkitError):
    """An image could not be decoded or encoded (corrupt, truncated, unsupported)."""


class SizeError(TexkitError, ValueError):
    """A size beyond the limits that protect memory."""


class UnknownValueError(TexkitError, ValueError):
    """A name that is not one of the valid choices (the message lists them)."""


class InvalidArgumentError(TexkitError, ValueError):
    """An argument out of range or inconsistent with the others."""


class SceneError(InvalidArgumentError):
    """A scene (file or dict) that cannot be built."""


class FilterError(InvalidArgumentError):
    """A filter or lookup that cannot be made."""


class EnvMapError(InvalidArgumentError):
    """An environment map of the wrong shape or settings."""


class ShapeError(TexkitError, ValueError):
    """An array of the wrong shape or dtype."""


class InternalError(TexkitError):
    """A bug in texkit (a Rust panic, caught at the boundary): the message
    says what failed; please report it with ``texkit.build_info()``."""


class MissingDependencyError(TexkitError, ImportError):
    """An optional dependency is not installed (the message names the
    ``pip install`` that brings it)."""


class DistributedError(TexkitError):
    """A Dask cluster could not be reached or a distributed run could not
    complete."""


#: What the native module raises for each kind of Rust error.
NATIVE_KINDS = {
    "not_found": TexkitFileNotFoundError,
    "io": TexkitOSError,
    "image": ImageError,
    "size": SizeError,
    "unknown_value": UnknownValueError,
    "scene": SceneError,
    "filter": FilterError,
    "envmap": EnvMapError,
    "invalid": InvalidArgumentError,
    "internal": InternalError,
}
