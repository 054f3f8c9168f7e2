"""Sample a texture along a plane to the horizon with each of texkit's
filters and save a comparison (matplotlib if installed, else a PNG strip
written by texkit).

    python examples/python/filters_plane.py [TEXTURE] [-o filters.png]

Without TEXTURE a fine checkerboard is made. The uv of each pixel and its
exact derivatives come from the plane's perspective mapping (the seed's
section 3): a camera at height 1 looking at the horizon sees the plane
y = 0 at pixel (x, y) through the ray r(x, y); uv = (X, Z) / 4 of the hit.
"""

import argparse

import numpy as np

import texkit

W, H = 320, 200


def plane_uv():
    """uv and its derivatives along x and y for every pixel of the ground."""
    x, y = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    tan = np.tan(np.radians(25))
    sx = (2 * x / W - 1) * tan * W / H
    sy = 1 - 2 * y / H
    # Ray (sx, sy - 0.25, -1) from height 1 (a slight downward tilt); the
    # plane y = 0 is reached at t = 1 / (0.25 - sy).
    down = 0.25 - sy
    ground = down > 1e-3
    t = np.where(ground, 1 / np.maximum(down, 1e-3), 0)
    u, v = sx * t / 4, t / 4
    # d/dx and d/dy of u = sx / (4 down), v = 1 / (4 down).
    dsx, dsy = 2 * tan * W / H / W, -2 / H
    dudx = dsx / (4 * np.maximum(down, 1e-3))
    dudy = sx * dsy / (4 * np.maximum(down, 1e-3) ** 2)
    dvdx = np.zeros_like(u)
    dvdy = dsy / (4 * np.maximum(down, 1e-3) ** 2)
    uv = np.stack([u, v], -1)
    return uv, np.stack([dudx, dvdx], -1), np.stack([dudy, dvdy], -1), ground


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("texture", nargs="?")
    p.add_argument("-o", "--output", default="filters.png")
    a = p.parse_args()
    if a.texture:
        tex = texkit.Texture.load(a.texture)
    else:
        j, i = np.mgrid[0:512, 0:512]
        tex = texkit.Texture.from_array((((i // 16 + j // 16) % 2) * 255).astype(np.uint8))
    uv, dx, dy, ground = plane_uv()
    panels = []
    for f in ("nearest", "bilinear", "trilinear", "aniso", "ewa", "sat"):
        img = tex.sample(uv, dx, dy, filter=f)
        img[~ground] = (0.6, 0.75, 1.0, 1.0)
        panels.append((f, img))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 3, figsize=(12, 5.5))
        for ax, (f, img) in zip(axes.flat, panels):
            ax.imshow(np.clip(img[..., :3], 0, 1) ** (1 / 2.2))
            ax.set_title(f)
            ax.axis("off")
        fig.tight_layout()
        fig.savefig(a.output, dpi=100)
    except ImportError:
        strip = np.concatenate([img for _, img in panels], 1)
        texkit.save_image(a.output, strip)
    print(f"wrote {a.output}")


if __name__ == "__main__":
    main()
