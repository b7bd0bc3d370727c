"""gjp.torch: autograd through the matched transpose."""
import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="torch not installed")
import gjp  # noqa: E402
import gjp.torch  # noqa: E402


def tiny():
    return gjp.VolumeGeometry((6, 5, 4)), gjp.circular_cone(3, 40.0, 80.0, 2.0), (4, 5)


def test_gradcheck_float64_through_float32_operators():
    vol, geom, det = tiny()
    A = gjp.torch.Projector(vol, geom, det)
    x = torch.rand(vol.array_shape, dtype=torch.float64, requires_grad=True)
    # The operators compute in float32: finite differences on a linear map
    # are exact but for rounding, eps 1e-2 keeps that below 1e-4 relative.
    assert torch.autograd.gradcheck(A, (x,), eps=1e-2, atol=1e-3, rtol=1e-3)
    y = torch.rand((3, 4, 5), dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(A.T, (y,), eps=1e-2, atol=1e-3, rtol=1e-3)


def test_batches_and_the_numpy_projector_agree():
    vol, geom, det = tiny()
    A = gjp.torch.Projector(vol, geom, det)
    P = gjp.Projector(vol, geom, det)
    xb = torch.rand((2, *vol.array_shape))
    yb = A(xb)
    assert yb.shape == (2, 3, 4, 5)
    for b in range(2):
        np.testing.assert_array_equal(yb[b].numpy(), P(xb[b].numpy()))
    # The gradient of <A x, w> is A^T w.
    x = torch.rand(vol.array_shape, requires_grad=True)
    w = torch.rand((3, 4, 5))
    (A(x) * w).sum().backward()
    np.testing.assert_allclose(x.grad.numpy(), P.T(w.numpy()), rtol=1e-5, atol=1e-6)


def test_torch_tensors_work_with_the_numpy_api():
    vol, geom, det = tiny()
    P = gjp.Projector(vol, geom, det)
    x = torch.rand(vol.array_shape)
    y = P(x)
    assert isinstance(y, torch.Tensor)
    np.testing.assert_array_equal(y.numpy(), P(x.numpy()))
    out = torch.empty((3, 4, 5))
    assert P.forward(x, out=out) is out
