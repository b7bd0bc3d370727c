"""Projectors, reconstruction and test objects on numpy arrays and torch CPU tensors.

Volumes are float32 arrays of shape (nz, ny, nx), C order (x fastest: gjp's
file layout); projection stacks are float32 arrays of shape (n_views, rows,
cols). Arrays are used where they lie: ``out`` arrays are written in place,
inputs are read in place (through the buffer protocol or DLPack), and an
array of another dtype, shape or order is refused with a ValueError naming
what was expected. Errors from the C++ runtime arrive as ``gjp.Error``, a
ValueError with the runtime's message.
"""
import collections
import os

import numpy as np

from . import _gjp
from .geometry import ConeVec, Parallel3dVec, VolumeGeometry

_PACKAGE = os.path.dirname(os.path.abspath(__file__))

IterationReport = collections.namedtuple("IterationReport", "iteration residual seconds")


def cli_path():
    """The gjp program installed with the package (gjp/bin/gjp)."""
    return os.path.join(_PACKAGE, "bin", "gjp")


def _is_torch(a):
    return type(a).__module__.split(".")[0] == "torch"


def _array(a, name, shape):
    if isinstance(a, np.ndarray) or hasattr(a, "__dlpack__"):
        return a
    raise ValueError(f"{name} must be a float32 array of shape {shape} (numpy or torch), got {type(a).__name__}")


def _empty(like, shape):
    if _is_torch(like):
        import torch
        return torch.empty(shape, dtype=torch.float32)
    return np.empty(shape, dtype=np.float32)


def _scene_args(vol, geom, detector_shape):
    if not isinstance(vol, VolumeGeometry):
        raise ValueError(f"vol must be a gjp.VolumeGeometry, got {type(vol).__name__}")
    if not isinstance(geom, (ConeVec, Parallel3dVec)):
        raise ValueError(f"geom must be a gjp.ConeVec or gjp.Parallel3dVec, got {type(geom).__name__}")
    if detector_shape is None:
        detector_shape = geom.detector_shape
    if detector_shape is None:
        raise ValueError("detector_shape (rows, cols) is needed: the geometry does not carry one")
    rows, cols = (int(n) for n in detector_shape)
    return (geom.beam, geom.vectors, vol.shape, vol.voxel_size, vol.offset, rows, cols)


def _views(views):
    # [] tells the extension "all views".
    if views is None:
        return []
    v = [int(k) for k in np.atleast_1d(np.asarray(views))]
    if not v:
        raise ValueError("views is empty: pass None for all views")
    return v


class Projector:
    """The projection operator of one scene: ``P(x)`` / ``P.forward`` (volume
    to projections) and ``P.T(y)`` / ``P.backward`` (its transpose: the
    matched backprojector of the same model).

    ``model``: "gjp-lin", "gjp-spl", "pencil", "pencil-2x2" (``gjp.models()``);
    ``backend``: "cpu" or "opencl"; ``library``: a directory made by
    ``gjp.compile`` (a scene's own projector), used for the forward direction.
    The runtime picks the fastest compiled form that runs the scene, in the
    widest instruction set this CPU has (``P.variant`` names it). Calls are
    safe from several threads; the GIL is released while pipelines run.
    """

    def __init__(self, vol, geom, detector_shape=None, model="gjp-lin", backend="cpu", library=None):
        args = _scene_args(vol, geom, detector_shape)
        self._core = _gjp.Projector(*args, model=str(model), backend=str(backend),
                                    library="" if library is None else os.fspath(library))
        self.vol, self.geom, self.detector_shape = vol, geom, (args[5], args[6])

    @property
    def volume_shape(self):
        """(nz, ny, nx)."""
        return self.vol.array_shape

    def projection_shape(self, n_views=None):
        """(n_views, rows, cols); all views by default."""
        return (self.geom.n_views if n_views is None else n_views, *self.detector_shape)

    @property
    def variant(self):
        """The compiled forward pipeline this projector runs."""
        return self._core.forward_variant

    @property
    def backward_variant(self):
        return self._core.backward_variant

    def forward(self, x, out=None, views=None):
        """The projections of volume ``x`` for ``views`` (indices, in that
        order; all by default), into ``out`` when given."""
        v = _views(views)
        shape = self.projection_shape(len(v) if v else None)
        x = _array(x, "x", self.volume_shape)
        if out is None:
            out = _empty(x, shape)
        self._core.forward(x, _array(out, "out", shape), v)
        return out

    __call__ = forward

    def backward(self, y, out=None, views=None):
        """The backprojection of ``y`` (one image per entry of ``views``; all
        views by default) into a volume, ``out`` when given (overwritten)."""
        v = _views(views)
        y = _array(y, "y", self.projection_shape(len(v) if v else None))
        if out is None:
            out = _empty(y, self.volume_shape)
        self._core.backward(y, _array(out, "out", self.volume_shape), v)
        return out

    @property
    def T(self):
        """The transpose: ``P.T(y)`` is ``P.backward(y)``, ``P.T.T`` is ``P``."""
        return _Transpose(self)

    def __repr__(self):
        return (f"gjp.Projector({self.vol!r}, {self.geom!r}, detector {self.detector_shape}: "
                f"{self.variant} / {self.backward_variant})")


class _Transpose:
    def __init__(self, p):
        self._p = p

    def __call__(self, y, out=None, views=None):
        return self._p.backward(y, out=out, views=views)

    forward = __call__

    def backward(self, x, out=None, views=None):
        return self._p.forward(x, out=out, views=views)

    @property
    def T(self):
        return self._p


def reconstruct(P, y, algorithm="sart", iterations=10, callback=None, relaxation=1.0, subsets=None,
                nonnegative=False, filter="ram-lak", out=None):
    """Reconstructs a volume from projections ``y`` (all of P's views).

    ``algorithm``: "sart" (one view per update), "os-sart" (``subsets``
    ordered subsets, 10 by default), "sirt", "cgls" (P's matched pair) or
    "fdk" (ramp ``filter``: ram-lak, shepp-logan, cosine, hamming, hann; a
    full circular scan). ``callback(report)`` runs after each iteration with
    an ``IterationReport(iteration, residual, seconds)``; an exception it
    raises stops the run. Returns the volume (``out`` when given)."""
    if not isinstance(P, Projector):
        raise ValueError(f"P must be a gjp.Projector, got {type(P).__name__}")
    y = _array(y, "y", P.projection_shape())
    if out is None:
        out = _empty(y, P.volume_shape)
    report = None if callback is None else (lambda i, r, s: callback(IterationReport(i, r, s)))
    _gjp.reconstruct(P._core, y, _array(out, "out", P.volume_shape), algorithm=str(algorithm),
                     iterations=int(iterations), relaxation=float(relaxation),
                     subsets=0 if subsets is None else int(subsets), nonnegative=bool(nonnegative),
                     filter=str(filter), callback=report)
    return out


def shepp_logan(shape, supersample=5):
    """The 3D modified Shepp-Logan phantom as a float32 volume: ``shape`` is the
    array's (nz, ny, nx), or a VolumeGeometry (the phantom fills its box)."""
    if isinstance(shape, VolumeGeometry):
        grid = shape.shape
    else:
        nz, ny, nx = (int(n) for n in shape)
        grid = (nx, ny, nz)
    out = np.empty((grid[2], grid[1], grid[0]), dtype=np.float32)
    _gjp.shepp_logan(grid, int(supersample), out)
    return out


def analytic(vol, geom, detector_shape=None, subpixels=8):
    """The exact line integrals of ``shepp_logan(vol)``'s ellipsoids through
    each pixel (``subpixels`` x ``subpixels`` rays per pixel, in double)."""
    args = _scene_args(vol, geom, detector_shape)
    out = np.empty((geom.n_views, args[5], args[6]), dtype=np.float32)
    _gjp.analytic(*args, int(subpixels), out)
    return out


def compile(scene_or_projector, directory, model="gjp-lin", target="host"):
    """Compiles a scene's own forward projector (only the code it needs: its
    beam, driving axes and form, its tuned schedule) into ``directory`` for
    ``Projector(..., library=directory)``. ``scene_or_projector``: a Projector
    or a ``(vol, geom, detector_shape)`` triple (``gjp.scene``'s return).
    ``target``: "host" or "host-opencl". Returns the directory."""
    if isinstance(scene_or_projector, Projector):
        p = scene_or_projector
        args = _scene_args(p.vol, p.geom, p.detector_shape)
        model = p._core.model
    else:
        args = _scene_args(*scene_or_projector)
    generator = os.path.join(_PACKAGE, "bin", "gjp_generators")
    if not os.environ.get("GJP_GENERATOR") and os.path.exists(generator):
        os.environ["GJP_GENERATOR"] = generator
    tuning = os.path.join(_PACKAGE, "share", "gjp", "tuned.json")
    return _gjp.compile(*args, model=str(model), target=str(target),
                        tuning_file=tuning if os.path.exists(tuning) else "", directory=os.fspath(directory))


def models():
    """The projector models compiled into this build."""
    return list(_gjp.model_names())
