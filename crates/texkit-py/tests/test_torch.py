"""texkit.torch against PyTorch: grid_sample's bilinear gradients (clamp /
border convention), torch.autograd.gradcheck, the mip forms."""

import os
import subprocess
import sys

import numpy as np
import pytest

# test.sh sets TEXKIT_REQUIRE_ALL: there a missing torch fails instead of skipping.
torch = __import__("torch") if os.environ.get("TEXKIT_REQUIRE_ALL") else pytest.importorskip("torch")
import texkit  # noqa: E402
import texkit.torch as tt  # noqa: E402


def test_import_texkit_imports_neither_torch_nor_jax():
    code = "import sys, texkit; sys.exit(int('torch' in sys.modules or 'jax' in sys.modules))"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_bilinear_equals_grid_sample_with_border_padding():
    torch.manual_seed(0)
    tex = torch.rand(2, 33, 24, 3, requires_grad=True)
    uv = (torch.rand(2, 40, 30, 2) * 1.4 - 0.2).requires_grad_()
    out = tt.texture(tex, uv, filter_mode="linear", boundary_mode="clamp")
    dy = torch.rand_like(out)
    (out * dy).sum().backward()
    t2 = tex.detach().clone().requires_grad_()
    u2 = uv.detach().clone().requires_grad_()
    ref = torch.nn.functional.grid_sample(
        t2.permute(0, 3, 1, 2), u2 * 2 - 1, mode="bilinear", padding_mode="border", align_corners=False
    ).permute(0, 2, 3, 1)
    (ref * dy).sum().backward()
    assert (out - ref).abs().max() < 1e-5
    for a, b in ((tex.grad, t2.grad), (uv.grad, u2.grad)):
        assert ((a - b).abs().max() / b.abs().max()) < 1e-4


def kink_free_inputs(dtype=torch.float32):
    # uv a third of the way between texel centres, isotropic footprints at
    # level 0.4: no kink within gradcheck's step.
    g = torch.arange(4, dtype=dtype)
    u = ((g[None, :] * 2 + 0.5 + 0.35) / 8).expand(3, 4)
    v = ((g[:3, None] * 2 + 0.5 + 0.6) / 8).expand(3, 4)
    uv = torch.stack([u, v], -1)[None].clone().requires_grad_()
    da = torch.zeros(1, 3, 4, 4, dtype=dtype)
    da[..., 0] = da[..., 3] = 2**0.4 / 8
    tex = (torch.rand(1, 8, 8, 2, dtype=dtype) * 0.6 + 0.2).requires_grad_()
    bias = torch.full((1, 3, 4), 0.3, dtype=dtype, requires_grad=True)
    return tex, uv, da.requires_grad_(), bias


@pytest.mark.filterwarnings("ignore:Input #:UserWarning")
def test_gradcheck():
    # texkit computes in float32: gradcheck in float32 with a step of 1e-3
    # and tolerances of 1e-2 (the float32 tolerance documented in
    # docs/ARCHITECTURE.md, "texture/grad/: gradients").
    torch.manual_seed(1)
    tex, uv, da, bias = kink_free_inputs()
    kw = dict(eps=1e-3, atol=1e-2, rtol=1e-2, nondet_tol=0.0)
    assert torch.autograd.gradcheck(lambda t, u: tt.texture(t, u, filter_mode="linear"), (tex, uv), **kw)
    f = lambda t, u, b: tt.texture(t, u, da.detach(), b, filter_mode="linear-mipmap-linear")  # noqa: E731
    assert torch.autograd.gradcheck(f, (tex, uv, bias), **kw)
    # float64 in, float32 computed, float64 gradients out.
    t64, u64, _, _ = kink_free_inputs(torch.float64)
    out = tt.texture(t64, u64, filter_mode="linear")
    out.sum().backward()
    assert out.dtype == torch.float32 and t64.grad.dtype == torch.float64 and u64.grad.dtype == torch.float64


def test_mip_forms_and_drop_in_order():
    torch.manual_seed(2)
    tex = torch.rand(1, 16, 16, 4, requires_grad=True)
    uv = torch.rand(1, 8, 8, 2)
    da = torch.full((1, 8, 8, 4), 0.0)
    da[..., 0] = da[..., 3] = 3 / 16
    # nvdiffrast's positional order: tex, uv, uv_da, mip_level_bias, mip, filter_mode.
    a = tt.texture(tex, uv, da, None, None, "linear-mipmap-linear")
    a.sum().backward()
    g_none = tex.grad.clone()
    tex.grad = None
    mip = tt.texture_construct_mip(tex)
    b = tt.texture(tex, uv, da, mip=mip)
    b.sum().backward()
    assert torch.equal(a, b) and torch.equal(tex.grad, g_none)
    # A list of level tensors: each gets its gradient.
    levels = [torch.from_numpy(lv[None]).requires_grad_() for lv in texkit._native.build_pyramid(tex.detach().numpy()[0])[1:]]
    c = tt.texture(tex, uv, da, mip=levels)
    c.sum().backward()
    assert torch.allclose(c, a, atol=1e-6)
    assert all(lv.grad is not None and lv.grad.shape == lv.shape for lv in levels)
    assert sum(float(lv.grad.sum()) for lv in levels) > 0
    with pytest.raises(texkit.errors.ShapeError, match="texkit runs on the CPU"):
        tt.texture(tex.to("meta"), uv)


def test_cube_maps_through_autograd():
    torch.manual_seed(3)
    tex = torch.rand(1, 6, 8, 8, 3, requires_grad=True)
    d = torch.randn(1, 5, 7, 3, requires_grad=True)
    da = (torch.randn(1, 5, 7, 6) * 0.2).requires_grad_()
    out = tt.texture(tex, d, da, filter_mode="linear-mipmap-linear", boundary_mode="cube")
    dy = torch.rand_like(out)
    out.backward(dy)
    want = texkit.texture_grad(tex.detach().numpy(), d.detach().numpy(), dy.numpy(), uv_da=da.detach().numpy(),
                               filter_mode="linear-mipmap-linear", boundary_mode="cube")
    for got, w in ((tex.grad, want.tex), (d.grad, want.uv), (da.grad, want.uv_da)):
        np.testing.assert_array_equal(got.numpy(), w)
