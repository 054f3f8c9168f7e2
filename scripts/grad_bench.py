#!/usr/bin/env python3
"""The backward pass's speed (issue 34's targets), alternated in one
process, best of N rounds:

- bilinear forward + backward through texkit.torch.texture against
  torch.nn.functional.grid_sample (padding_mode='border',
  align_corners=False: texkit's clamp convention): 512^2 lookups of a
  1024^2 RGB texture, gradients for the texture and uv (target: at least
  1.0x grid_sample's speed);
- texkit.texture_grad against texkit.texture for trilinear (target:
  backward within 3x its forward), aniso and EWA (reported), with a
  prebuilt pyramid so that neither side pays the build; and the pyramid's
  adjoint on its own.

Usage: python scripts/grad_bench.py [--rounds 7] [--threads N]
"""

import argparse
import time

import numpy as np


def best(f, rounds, calls=1):
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        times.append((time.perf_counter() - t0) / calls)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--threads", type=int, default=None)
    a = ap.parse_args()
    import torch

    import texkit
    import texkit.torch as tt

    if a.threads:
        torch.set_num_threads(a.threads)
        texkit.set_threads(a.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; texkit {texkit.build_info()}")
    rng = np.random.default_rng(0)
    tex_np = rng.random((1, 1024, 1024, 3), dtype=np.float32)
    uv_np = rng.random((1, 512, 512, 2), dtype=np.float32)
    tex = torch.from_numpy(tex_np).requires_grad_()
    uv = torch.from_numpy(uv_np).requires_grad_()
    tex_nchw = tex.detach().permute(0, 3, 1, 2).contiguous().requires_grad_()
    grid = (uv.detach() * 2 - 1).requires_grad_()
    dy = torch.from_numpy(rng.random((1, 512, 512, 3), dtype=np.float32))
    dy_nchw = dy.permute(0, 3, 1, 2).contiguous()

    def ours():
        tex.grad = uv.grad = None
        out = tt.texture(tex, uv, filter_mode="linear", boundary_mode="clamp")
        out.backward(dy)

    def theirs():
        tex_nchw.grad = grid.grad = None
        out = torch.nn.functional.grid_sample(tex_nchw, grid, mode="bilinear", padding_mode="border", align_corners=False)
        out.backward(dy_nchw)

    ts = {"texkit": [], "grid_sample": []}
    for _ in range(a.rounds):
        ts["texkit"].append(best(ours, 1))
        ts["grid_sample"].append(best(theirs, 1))
    t_ours, t_theirs = min(ts["texkit"]), min(ts["grid_sample"])
    print(f"bilinear fwd+bwd, 512^2 lookups of 1024^2 RGB: texkit.torch {t_ours * 1e3:.1f} ms, "
          f"grid_sample {t_theirs * 1e3:.1f} ms: texkit at {t_theirs / t_ours:.2f}x grid_sample's speed")

    # Forward and backward of the mip-mapped filters, prebuilt pyramid.
    ang = rng.random((1, 512, 512)) * 2 * np.pi
    s1 = 1 + 7 * rng.random((1, 512, 512))
    s2 = 1 + 2 * rng.random((1, 512, 512))
    da = np.stack([s1 * np.cos(ang), -s2 * np.sin(ang), s1 * np.sin(ang), s2 * np.cos(ang)], -1).astype(np.float32) / 1024
    mip = texkit.texture_construct_mip(tex_np)
    mip.levels()
    dyn = dy.numpy()
    for mode in ("linear-mipmap-linear", "aniso", "ewa"):
        f = lambda: texkit.texture(tex_np, uv_np, da, mip=mip, filter_mode=mode)  # noqa: E731
        b = lambda: texkit.texture_grad(tex_np, uv_np, dyn, uv_da=da, mip=mip, filter_mode=mode)  # noqa: E731
        tf, tb = [], []
        for _ in range(max(2, a.rounds // 2)):
            tf.append(best(f, 1))
            tb.append(best(b, 1))
        print(f"{mode}: forward {min(tf) * 1e3:.1f} ms, backward {min(tb) * 1e3:.1f} ms "
              f"(texel, uv and uv_da gradients, the pyramid's adjoint included): {min(tb) / min(tf):.2f}x the forward")
    levels = mip.levels()[0]
    grads = [np.ones_like(lv) for lv in levels]
    t = best(lambda: texkit._native.pyramid_adjoint(levels, grads), a.rounds)
    print(f"pyramid adjoint alone (1024^2 RGB, {len(levels)} levels): {t * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
