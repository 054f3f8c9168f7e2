"""Recover a texture from renders by gradient descent through
texkit.torch.texture, as nvdiffrast's earth sample does, for the bilinear,
trilinear and EWA filters.

    python examples/python/fit_texture.py [--steps 150] [--out fit_texture.png]

A textured square (uv 0 .. 1) is seen from
eight views, from overhead down to 4 degrees above it. texkit's renderer
gives each pixel's uv (the ``uv`` AOV) and its exact derivatives (the
``uv_da`` AOV); the targets are the same views rendered with the true
texture at 16 samples a pixel (EWA). Starting from grey, Adam fits the
texture so that texture(tex, uv, uv_da) matches the targets, once per
filter. Reported: each fitted texture's PSNR against the truth, and the
PSNR of the grazing views (at most 12 degrees) rendered with it; the
figure shows the fits and their errors. The fit is a linear least-squares
problem, so each filter's fit converges to its own optimum.

Needs torch (``pip install 'texkit[torch]'``).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np
import torch

import texkit
import texkit.torch as tt

FILTERS = ("linear", "linear-mipmap-linear", "ewa")
#: (elevation in degrees, azimuth in degrees) of the views.
VIEWS = ((90, 0), (60, 20), (45, 200), (30, 110), (20, 300), (12, 45), (8, 160), (4, 250))
GRAZING = 12


def truth_texture(n: int) -> np.ndarray:
    """An n x n RGB texture with structure at every scale: an 8 x 8
    checker, colour waves and fine stripes."""
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n
    checker = ((np.floor(8 * x) + np.floor(8 * y)) % 2).astype(np.float32)
    r = 0.5 + 0.35 * np.sin(2 * np.pi * (3 * x + y))
    g = 0.5 + 0.35 * np.cos(2 * np.pi * (2 * y - x))
    stripes = 0.5 + 0.5 * np.sin(2 * np.pi * n / 4 * (x + y))
    b = 0.3 * checker + 0.5 * stripes + 0.1
    rgb = np.stack([0.6 * r + 0.3 * checker, 0.7 * g + 0.2 * stripes, b], -1)
    return np.clip(rgb, 0.02, 0.98).astype(np.float32)


def scene(texture_path: str, view, size: int) -> dict:
    elev, azim = np.radians(view[0]), np.radians(view[1])
    dist = 2.6
    eye = [dist * np.cos(elev) * np.sin(azim), dist * np.sin(elev), dist * np.cos(elev) * np.cos(azim)]
    up = [0.0, 0.0, -1.0] if view[0] == 90 else [0.0, 1.0, 0.0]
    return {
        "output": {"width": size, "height": size, "background": [0, 0, 0]},
        "camera": {"position": eye, "look_at": [0, 0, 0], "up": up, "fov_y": 50},
        "textures": [{"name": "truth", "file": texture_path, "filter": "ewa", "wrap": "repeat"}],
        "materials": [{"name": "m", "base_color": "truth", "lighting": "unlit"}],
        "objects": [{
            "type": "quad",
            "material": "m",
            "positions": [[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]],
            "uvs": [[0, 1], [1, 1], [1, 0], [0, 0]],
        }],
    }


def views(texture_path: str, size: int, spp: int):
    """uv [V, H, W, 2], uv_da [V, H, W, 4], coverage [V, H, W, 1] and the
    targets [V, H, W, 3] of every view."""
    uv, da, mask, target = [], [], [], []
    for v in VIEWS:
        s = scene(texture_path, v, size)
        a = texkit.render(s, aov="uv", spp=1)
        uv.append(a[..., :2])
        mask.append(a[..., 3:4] > 0.5)
        da.append(texkit.render(s, aov="uv_da", spp=1))
        target.append(texkit.render(s, spp=spp)[..., :3])
    return (np.stack(uv), np.stack(da), np.stack(mask).astype(np.float32), np.stack(target))


def psnr(a, b, mask=None) -> float:
    err = (np.asarray(a, np.float64) - b) ** 2
    mse = err.mean() if mask is None else (err * mask).sum() / (mask.sum() * err.shape[-1])
    return float(10 * np.log10(1.0 / mse))


def fit(mode: str, uv, da, mask, target, n: int, steps: int, lr: float) -> np.ndarray:
    tex = torch.full((1, n, n, 3), 0.5, requires_grad=True)
    opt = torch.optim.Adam([tex], lr=lr)
    uv_t, da_t = torch.from_numpy(uv), torch.from_numpy(da)
    mask_t, target_t = torch.from_numpy(mask), torch.from_numpy(target)
    count = mask_t.sum() * 3
    for _ in range(steps):
        opt.zero_grad()
        out = tt.texture(tex, uv_t, da_t, filter_mode=mode, boundary_mode="wrap")
        loss = (((out - target_t) * mask_t) ** 2).sum() / count
        loss.backward()
        opt.step()
        with torch.no_grad():
            tex.clamp_(0.0, 1.0)
    return tex.detach().numpy()[0]


def run(n: int = 128, size: int = 192, spp: int = 4, steps: int = 150, lr: float = 0.03) -> dict:
    """Fits the texture with each filter; returns the figures and images."""
    with tempfile.TemporaryDirectory() as d:
        # The truth is what the scene's PNG holds (8-bit sRGB), read back.
        path = os.path.join(d, "truth.png")
        texkit.save_image(path, np.concatenate([truth_texture(n), np.ones((n, n, 1), np.float32)], -1))
        truth = np.ascontiguousarray(texkit.load_image(path)[..., :3])
        uv, da, mask, target = views(path, size, spp)
    grazing = np.array([v[0] <= GRAZING for v in VIEWS])
    result = {"texture": n, "views": len(VIEWS), "size": size, "steps": steps, "fits": {}}
    images = {"truth": truth, "target": target[-1]}
    for mode in FILTERS:
        t0 = time.perf_counter()
        tex = fit(mode, uv, da, mask, target, n, steps, lr)
        seconds = time.perf_counter() - t0
        again = tt.texture(torch.from_numpy(tex)[None], torch.from_numpy(uv[grazing]), torch.from_numpy(da[grazing]), filter_mode=mode).numpy()
        result["fits"][mode] = {
            "texture_psnr": psnr(tex, truth),
            "grazing_view_psnr": psnr(again, target[grazing], mask[grazing]),
            "seconds": round(seconds, 1),
        }
        images[mode] = tex
    return {"figures": result, "images": images}


def figure(images: dict, out: str) -> None:
    """Top row: the truth, the bilinear, trilinear and EWA fits (each 2x)
    and the 4-degree target view; bottom row: each fit's error against the
    truth, times 8."""
    keys = ("truth",) + FILTERS
    big = lambda t: np.repeat(np.repeat(t, 2, 0), 2, 1)  # noqa: E731
    top = [big(images[k]) for k in keys] + [images["target"]]
    bottom = [np.zeros_like(top[0])] + [big(np.clip(8 * np.abs(images[k] - images["truth"]), 0, 1)) for k in FILTERS]
    h = max(t.shape[0] for t in top)

    def row(tiles):
        pad = lambda t: np.pad(t, ((0, h - t.shape[0]), (0, 8), (0, 0)), constant_values=1.0)  # noqa: E731
        return np.concatenate([pad(t) for t in tiles], 1)

    a, b = row(top), row(bottom)
    b = np.pad(b, ((0, 8), (0, a.shape[1] - b.shape[1]), (0, 0)), constant_values=1.0)
    strip = np.concatenate([a, np.ones((8,) + a.shape[1:], np.float32), b], 0)
    rgba = np.concatenate([strip, np.ones(strip.shape[:2] + (1,), np.float32)], -1)
    texkit.save_image(out, rgba)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--texture", type=int, default=128, help="side of the fitted texture")
    ap.add_argument("--size", type=int, default=192, help="side of each view")
    ap.add_argument("--out", default="fit_texture.png", help="the figure (PNG)")
    a = ap.parse_args()
    r = run(a.texture, a.size, steps=a.steps)
    print(json.dumps(r["figures"], indent=2))
    figure(r["images"], a.out)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
