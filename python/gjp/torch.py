"""gjp operators as torch.autograd Functions (torch is imported only here).

``gjp.torch.Projector(vol, geom, detector_shape, ...)`` is a torch.nn.Module:
``A(x)`` projects a volume (nz, ny, nx) or a batch (b, nz, ny, nx) of float32
CPU tensors, and its gradient is the backprojection of the incoming gradient
(the matched transpose, so gradients are exact); ``A.T(y)`` backprojects, with
the projection as its gradient.
"""
import torch

from . import projector as _projector


def _batched(op, t, item_shape, out_shape):
    """op(item, out) over a leading batch dimension, if any."""
    t = t.detach().to(torch.float32).contiguous()
    if t.dim() == len(item_shape):
        out = torch.empty(out_shape, dtype=torch.float32)
        op(t, out)
        return out
    if t.dim() != len(item_shape) + 1 or tuple(t.shape[1:]) != tuple(item_shape):
        raise ValueError(f"expected a tensor of shape {tuple(item_shape)} or (batch, {', '.join(map(str, item_shape))}), "
                         f"got {tuple(t.shape)}")
    out = torch.empty((t.shape[0], *out_shape), dtype=torch.float32)
    for b in range(t.shape[0]):
        op(t[b], out[b])
    return out


def _project(p, x, views):
    return _batched(lambda i, o: p.forward(i, out=o, views=views), x, p.volume_shape,
                    p.projection_shape(None if views is None else len(views)))


def _backproject(p, y, views):
    return _batched(lambda i, o: p.backward(i, out=o, views=views), y,
                    p.projection_shape(None if views is None else len(views)), p.volume_shape)


class ForwardFunction(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, p, views):
        ctx.p, ctx.views, ctx.dtype = p, views, x.dtype
        return _project(p, x, views).to(x.dtype)

    @staticmethod
    def backward(ctx, grad):
        return _backproject(ctx.p, grad, ctx.views).to(ctx.dtype), None, None


class BackwardFunction(torch.autograd.Function):
    @staticmethod
    def forward(ctx, y, p, views):
        ctx.p, ctx.views, ctx.dtype = p, views, y.dtype
        return _backproject(p, y, views).to(y.dtype)

    @staticmethod
    def backward(ctx, grad):
        return _project(ctx.p, grad, ctx.views).to(ctx.dtype), None, None


class Projector(torch.nn.Module):
    """A gjp.Projector with autograd: forward projection, gradient through its
    transpose. Arguments as gjp.Projector; ``views`` restricts every call."""

    def __init__(self, vol, geom, detector_shape=None, model="gjp-lin", backend="cpu", library=None, views=None):
        super().__init__()
        self.projector = _projector.Projector(vol, geom, detector_shape, model=model, backend=backend,
                                              library=library)
        self.views = None if views is None else [int(k) for k in views]

    def forward(self, x):
        return ForwardFunction.apply(x, self.projector, self.views)

    @property
    def T(self):
        return _Transposed(self)


class _Transposed(torch.nn.Module):
    def __init__(self, a):
        super().__init__()
        self.a = a

    def forward(self, y):
        return BackwardFunction.apply(y, self.a.projector, self.a.views)

    @property
    def T(self):
        return self.a
