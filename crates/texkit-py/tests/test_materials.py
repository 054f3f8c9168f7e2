"""Material channels and order-independent transparency through Python."""

import numpy as np

import texkit


def _plane(z, material):
    return {
        "type": "quad",
        "material": material,
        "positions": [[-3, -3, z], [3, -3, z], [3, 3, z], [-3, 3, z]],
    }


def _scene(order):
    planes = {"red": _plane(0.0, "red"), "green": _plane(-0.5, "green")}
    return {
        "output": {"width": 8, "height": 8, "background": [0, 0, 1]},
        "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0]},
        "textures": [{"name": "c", "pattern": "checker", "size": 4, "squares": 2, "filter": "nearest"}],
        "materials": [
            {"name": "red", "base_color": [1, 0, 0], "opacity": 0.25},
            {"name": "green", "base_color": {"texture": "c", "factor": [0, 1, 0]}, "opacity": 0.5},
        ],
        "objects": [planes[k] for k in order],
    }


def test_transparent_planes_composite_in_depth_order_whatever_the_draw_order():
    a = texkit.render(_scene(["red", "green"]))
    b = texkit.render(_scene(["green", "red"]))
    np.testing.assert_array_equal(a, b)
    # Front to back: red 0.25, then the checker's white or black squares in
    # green at 0.5, then the blue background.
    g = a[..., 1] / (0.75 * 0.5)
    assert set(np.round(np.unique(g), 4)) <= {0.0, 1.0}
    np.testing.assert_allclose(a[..., 0], 0.25, atol=1e-6)
    np.testing.assert_allclose(a[..., 2], 0.75 * 0.5, atol=1e-6)
