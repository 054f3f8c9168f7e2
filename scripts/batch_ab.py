"""A/B of two texkit wheels against cv2 in one process (docs/PERFORMANCE.md).

  unzip -q old.whl -d /tmp/ab/o && mv /tmp/ab/o/texkit /tmp/ab/texkit_old
  unzip -q new.whl -d /tmp/ab/n && mv /tmp/ab/n/texkit /tmp/ab/texkit_new
  TEXKIT_AB=/tmp/ab python scripts/batch_ab.py [workload ...]

cv2, old and new alternate seven times on the workloads of
../shared/bench/batch_vs_opencv.py; each side keeps its minimum, so the
new/old ratio does not drift with the machine's load as separate runs do.
"""
import os, sys, time, numpy as np
sys.path.insert(0, os.environ.get("TEXKIT_AB", "/tmp/ab"))
import cv2, texkit_old as A, texkit_new as B
cv2.setNumThreads(2)
rng = np.random.default_rng(1)
tex8 = rng.integers(0, 256, (2048, 2048, 4), dtype=np.uint8)
TA, TB = A.Texture.from_array(tex8, srgb=False), B.Texture.from_array(tex8, srgb=False)
N = 2048*2048
mx = rng.random((2048, 2048), dtype=np.float32) * 2048
my = rng.random((2048, 2048), dtype=np.float32) * 2048
uv = np.ascontiguousarray(np.stack([mx/2048, my/2048], -1).reshape(-1, 2).astype(np.float32))
yy, xx = np.mgrid[0:2048, 0:2048].astype(np.float32)
cx, cy = xx * 0.99 + 3.3, yy * 0.98 + 1.7
uvc = np.ascontiguousarray(np.stack([(cx + 0.5) / 2048, (cy + 0.5) / 2048], -1).reshape(-1, 2))
big = rng.integers(0, 256, (4096, 4096, 4), dtype=np.uint8)
pts64 = np.ascontiguousarray((rng.random((3, 4_000_000), dtype=np.float32) * 100).T.astype(np.float64))
M = 1 << 20
u1 = rng.random((M, 2), dtype=np.float32)
major = np.exp(rng.uniform(np.log(1 / 2048), np.log(1 / 4), M)).astype(np.float32)
an = np.exp(rng.uniform(0, np.log(16), M)).astype(np.float32)
ang = rng.uniform(0, np.pi, M).astype(np.float32)
dx = np.ascontiguousarray(np.stack([major * np.cos(ang), major * np.sin(ang)], -1).astype(np.float32))
dy = np.ascontiguousarray(np.stack([-major / an * np.sin(ang), major / an * np.cos(ang)], -1).astype(np.float32))
def pyr():
    x = big
    while x.shape[0] > 1:
        x = cv2.resize(x, (x.shape[1] // 2, x.shape[0] // 2), interpolation=cv2.INTER_AREA)
cases = {
 "bilinear_scattered": (lambda: cv2.remap(tex8, mx - 0.5, my - 0.5, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP), lambda T, m: T.sample(uv, filter="bilinear", wrap="repeat")),
 "nearest_scattered": (lambda: cv2.remap(tex8, mx - 0.5, my - 0.5, cv2.INTER_NEAREST, borderMode=cv2.BORDER_WRAP), lambda T, m: T.sample(uv, filter="nearest", wrap="repeat")),
 "bilinear_coherent": (lambda: cv2.remap(tex8, cx, cy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP), lambda T, m: T.sample(uvc, filter="bilinear", wrap="repeat")),
 "trilinear": (None, lambda T, m: T.sample(u1, dx, dy, filter="trilinear", wrap="repeat")),
 "pyramid_linear8": (pyr, lambda T, m: m.Texture.from_array(big, srgb=False)),
 "pyramid_srgb8": (pyr, lambda T, m: m.Texture.from_array(big, srgb=True)),
 "perlin3d_f64": (None, lambda T, m: m.noise.perlin(pts64)),
 "fbm_f64": (None, lambda T, m: m.noise.fbm(pts64[:1_000_000], octaves=6)),
 "turbulence_f64": (None, lambda T, m: m.noise.turbulence(pts64[:1_000_000], octaves=6)),
}
only = sys.argv[1:] or list(cases)
for name in only:
    fc, ft = cases[name]
    tc, ta, tb = [], [], []
    for _ in range(7):
        if fc:
            t = time.perf_counter(); fc(); tc.append(time.perf_counter() - t)
        t = time.perf_counter(); ft(TA, A); ta.append(time.perf_counter() - t)
        t = time.perf_counter(); ft(TB, B); tb.append(time.perf_counter() - t)
    c = min(tc) if tc else float("nan")
    print(f"{name}: cv2 {c*1e3:.1f} ms, old {min(ta)*1e3:.1f} ms ({c/min(ta):.2f}x cv2), new {min(tb)*1e3:.1f} ms ({c/min(tb):.2f}x cv2); new/old time {min(tb)/min(ta):.2f}")
