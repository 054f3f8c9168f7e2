import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def texkit_bin():
    """The texkit CLI (TEXKIT_BIN, else the workspace's build)."""
    env = os.environ.get("TEXKIT_BIN")
    candidates = [env] if env else []
    candidates += [str(ROOT / "target" / p / "texkit") for p in ("debug", "release")]
    candidates.append(shutil.which("texkit"))
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    pytest.fail("the texkit CLI is not built; run `cargo build -p texkit-cli` or set TEXKIT_BIN")
