"""4M lookups through texkit.Texture.sample, for docs/PERFORMANCE.md.

The same workload as `cargo bench -p texkit --bench sampling --
lookups_4M_2048_rgba8_srgb`: a 2048 x 2048 random sRGB texture, 4M
lookups at random uv; trilinear with random derivatives (footprints of
1/2048 to 2^10/2048), bilinear without. With OpenImageIO's and OpenCV's
Python bindings importable, their figures are printed beside (OIIO: one
lookup per call, so on 100k lookups; cv2.remap: bilinear on 4M pixels).

    python crates/texkit-py/bench/bench_sample.py
"""

import time

import numpy as np

import texkit

N = 1 << 22


def best(f, runs=5):
    t = []
    for _ in range(runs):
        s = time.perf_counter()
        f()
        t.append(time.perf_counter() - s)
    return min(t)


def main():
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, size=(2048, 2048, 4), dtype=np.uint8)
    tex = texkit.Texture.from_array(img)
    uv = rng.random((N, 2), dtype=np.float32)
    s = (2.0 ** (rng.random(N, dtype=np.float32) * 10) / 2048).astype(np.float32)
    a = (rng.random(N, dtype=np.float32) * 2 * np.pi).astype(np.float32)
    dx = np.stack([np.cos(a) * s, np.sin(a) * s], -1).astype(np.float32)
    q = 0.25 + rng.random(N, dtype=np.float32)
    dy = np.stack([-np.sin(a) * s * q, np.cos(a) * s * q], -1).astype(np.float32)
    t = best(lambda: tex.sample(uv, dx, dy, filter="trilinear"))
    print(f"texkit Texture.sample trilinear, 4M random derivatives: {t * 1e3:.1f} ms ({N / t / 1e6:.1f} M/s)")
    t = best(lambda: tex.sample(uv, filter="bilinear"))
    print(f"texkit Texture.sample bilinear, 4M scattered: {t * 1e3:.1f} ms ({N / t / 1e6:.1f} M/s)")
    coherent = np.stack(np.meshgrid(np.arange(2048), np.arange(2048)), -1).reshape(-1, 2).astype(np.float32)
    cuv = ((coherent * np.array([0.99, 0.98], np.float32) + np.array([3.8, 2.2], np.float32)) / 2048).astype(np.float32)
    t = best(lambda: tex.sample(cuv, filter="bilinear"))
    print(f"texkit Texture.sample bilinear, 4M coherent (a warp): {t * 1e3:.1f} ms ({N / t / 1e6:.1f} M/s)")
    try:
        import cv2

        f = img.astype(np.float32) / 255
        mx = (cuv[:, 0] * 2048 - 0.5).reshape(2048, 2048)
        my = (cuv[:, 1] * 2048 - 0.5).reshape(2048, 2048)
        t = best(lambda: cv2.remap(f, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP))
        print(f"cv2.remap bilinear (float32 RGBA), 4M coherent: {t * 1e3:.1f} ms ({N / t / 1e6:.1f} M/s)")
    except ImportError:
        pass
    try:
        import os
        import tempfile

        import OpenImageIO as oiio

        path = os.path.join(tempfile.mkdtemp(), "t.exr")
        buf = oiio.ImageBuf(oiio.ImageSpec(2048, 2048, 4, "float"))
        buf.set_pixels(oiio.ROI(), img.astype(np.float32) / 255)
        buf.write(path)
        ts = oiio.TextureSystem()
        opt = oiio.TextureOpt()
        opt.mipmode = oiio.MipMode.Trilinear
        n = 100_000
        start = time.perf_counter()
        for k in range(n):
            ts.texture(path, opt, float(uv[k, 0]), float(uv[k, 1]), float(dx[k, 0]), float(dx[k, 1]), float(dy[k, 0]), float(dy[k, 1]), 4)
        t = time.perf_counter() - start
        print(f"OpenImageIO TextureSystem.texture trilinear, one lookup a call: {n / t / 1e6:.3f} M/s")
    except ImportError:
        pass


if __name__ == "__main__":
    main()
