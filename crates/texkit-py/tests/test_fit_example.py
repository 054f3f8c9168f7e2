"""examples/python/fit_texture.py, short: a texture fitted through
texkit.torch.texture from renders recovers the truth far beyond the grey
start, and mip-mapping beats bilinear on the texture."""

import os
import sys
from pathlib import Path

import numpy as np
import pytest

torch = __import__("torch") if os.environ.get("TEXKIT_REQUIRE_ALL") else pytest.importorskip("torch")
sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "examples" / "python"))
import fit_texture  # noqa: E402


def test_fit_recovers_the_texture(tmp_path):
    r = fit_texture.run(n=32, size=64, spp=2, steps=60, lr=0.05)
    fits = r["figures"]["fits"]
    truth = r["images"]["truth"]
    grey = fit_texture.psnr(np.full_like(truth, 0.5), truth)
    for mode, f in fits.items():
        assert f["texture_psnr"] > grey + 8, (mode, f, grey)
    assert fits["linear-mipmap-linear"]["texture_psnr"] > fits["linear"]["texture_psnr"], fits
    fit_texture.figure(r["images"], str(tmp_path / "fit.png"))
    assert (tmp_path / "fit.png").stat().st_size > 1000
