"""A scene dict (the scene-file schema) written as TOML text."""

from __future__ import annotations

import math
from typing import Any

from .errors import SceneError


def _value(v: Any, where: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise SceneError(f"{where} is {v}; scene numbers must be finite")
        return repr(float(v))  # numpy scalars repr as np.float64(...)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if hasattr(v, "tolist"):
        return _value(v.tolist(), where)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, where) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x, f'{where}.{k}')}" for k, x in v.items()) + " }"
    raise SceneError(f"{where} is a {type(v).__name__}; expected a number, string, bool, list or dict")


def dumps(scene: dict) -> str:
    """TOML text of a scene dict: top-level dicts become tables, lists of
    dicts arrays of tables."""
    if not isinstance(scene, dict):
        raise SceneError(f"a scene is a path or a dict; got {type(scene).__name__}")
    lines = []
    for key, value in scene.items():
        if isinstance(value, dict):
            lines.append(f"[{key}]")
            lines.extend(f"{k} = {_value(v, f'{key}.{k}')}" for k, v in value.items())
        elif isinstance(value, (list, tuple)) and value and all(isinstance(x, dict) for x in value):
            for i, item in enumerate(value):
                lines.append(f"[[{key}]]")
                lines.extend(f"{k} = {_value(v, f'{key}[{i}].{k}')}" for k, v in item.items())
        else:
            raise SceneError(f"scene key '{key}' must be a table (dict) or a list of tables")
        lines.append("")
    return "\n".join(lines)
