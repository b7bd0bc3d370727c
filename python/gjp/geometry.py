"""Volume grids and projection geometries, in gjp's conventions (docs/conventions.md).

Geometry is ASTRA's vector form in mm: one row of 12 numbers per view.
``ConeVec`` rows are ``src, d, u, v`` (source, detector centre, the step to
the next column, the step to the next row); ``Parallel3dVec`` rows are
``ray, d, u, v``. Volumes are arrays of shape ``(nz, ny, nx)`` (C order, x
fastest), while ``VolumeGeometry.shape`` is ``(nx, ny, nz)`` as in ASTRA's
and gjp's files.
"""
import numpy as np

from . import _gjp


def _triple(value, name, positive):
    v = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)).copy()
    if not np.all(np.isfinite(v)) or (positive and not np.all(v > 0)):
        raise ValueError(f"{name} must be {'positive ' if positive else ''}finite numbers, got {tuple(v)}")
    return tuple(float(x) for x in v)


class VolumeGeometry:
    """A grid of ``shape = (nx, ny, nz)`` voxels of ``voxel_size`` mm, centred
    at ``offset`` mm (voxel centres at ``(i - (n - 1) / 2) * size + offset``)."""

    def __init__(self, shape, voxel_size=(1.0, 1.0, 1.0), offset=(0.0, 0.0, 0.0)):
        s = tuple(int(n) for n in shape)
        if len(s) != 3 or min(s) < 1:
            raise ValueError(f"shape must be three positive voxel counts (nx, ny, nz), got {tuple(shape)}")
        self.shape = s
        self.voxel_size = _triple(voxel_size, "voxel_size", True)
        self.offset = _triple(offset, "offset", False)

    @property
    def array_shape(self):
        """The shape of a volume array: (nz, ny, nx)."""
        nx, ny, nz = self.shape
        return (nz, ny, nx)

    def __repr__(self):
        return f"VolumeGeometry(shape={self.shape}, voxel_size={self.voxel_size}, offset={self.offset})"

    def __eq__(self, other):
        return isinstance(other, VolumeGeometry) and (self.shape, self.voxel_size, self.offset) == (
            other.shape, other.voxel_size, other.offset)


class _VectorGeometry:
    beam = ""

    def __init__(self, vectors, detector_shape=None):
        v = np.array(vectors, dtype=np.float64, order="C", copy=True)
        if v.ndim != 2 or v.shape[1] != 12 or v.shape[0] < 1:
            raise ValueError(f"{type(self).__name__} vectors must have shape (n_views, 12), got {v.shape}")
        if not np.all(np.isfinite(v)):
            bad = int(np.argwhere(~np.isfinite(v))[0][0])
            raise ValueError(f"{type(self).__name__} vectors: view {bad} holds NaN or Inf")
        self.vectors = v
        # Optional: the detector the rows were made for (circular_cone, scene).
        self.detector_shape = None if detector_shape is None else _detector(detector_shape)

    @property
    def n_views(self):
        return self.vectors.shape[0]

    def __len__(self):
        return self.n_views

    def __repr__(self):
        return f"{type(self).__name__}({self.n_views} views)"


class ConeVec(_VectorGeometry):
    """Cone-beam rows: source, detector centre, u (next column), v (next row), mm."""
    beam = "cone_vec"


class Parallel3dVec(_VectorGeometry):
    """Parallel-beam rows: ray direction, detector centre, u, v, mm."""
    beam = "parallel3d_vec"


def _detector(detector_shape):
    d = tuple(int(n) for n in detector_shape)
    if len(d) != 2 or min(d) < 1:
        raise ValueError(f"detector_shape must be (rows, cols), two positive counts, got {tuple(detector_shape)}")
    return d


def circular_cone(n_angles, source_origin, source_detector, pixel_size, detector_shape=None, arc_degrees=360.0):
    """ASTRA's circular ``cone`` scan about z as ``ConeVec`` rows: ``n_angles``
    views at ``k * arc / n_angles`` degrees, source ``source_origin`` mm from
    the rotation axis, detector ``source_detector`` mm from the source,
    pixels of ``pixel_size`` mm (one number, or (du, dv): along a row, along a
    column)."""
    du, dv = np.broadcast_to(np.asarray(pixel_size, dtype=np.float64), (2,))
    rows = _gjp.circular_cone_rows(float(source_origin), float(source_detector), float(du), float(dv), int(n_angles),
                                   float(arc_degrees))
    return ConeVec(rows, detector_shape)


def scene(name):
    """A benchmark scene of docs/conventions.md ("S<N>" cone, "P<N>" parallel):
    ``(vol, geom, detector_shape)``."""
    beam, rows, shape, spacing, offset, n_rows, n_cols = _gjp.named_scene(name)
    cls = ConeVec if beam == "cone_vec" else Parallel3dVec
    return VolumeGeometry(shape, spacing, offset), cls(rows, (n_rows, n_cols)), (n_rows, n_cols)


# ---- ASTRA -----------------------------------------------------------------

def _astra_volume(vol_geom):
    try:
        nx, ny = int(vol_geom["GridColCount"]), int(vol_geom["GridRowCount"])
        nz = int(vol_geom["GridSliceCount"])
    except KeyError as e:
        raise ValueError(f"ASTRA vol_geom lacks {e.args[0]} (a 3D volume geometry, astra.create_vol_geom(rows, "
                         "cols, slices))") from None
    o = vol_geom.get("option", {})
    lo = [o.get("WindowMinX", -nx / 2), o.get("WindowMinY", -ny / 2), o.get("WindowMinZ", -nz / 2)]
    hi = [o.get("WindowMaxX", nx / 2), o.get("WindowMaxY", ny / 2), o.get("WindowMaxZ", nz / 2)]
    n = [nx, ny, nz]
    size = [(hi[k] - lo[k]) / n[k] for k in range(3)]
    offset = [(hi[k] + lo[k]) / 2 for k in range(3)]
    return VolumeGeometry((nx, ny, nz), size, offset)


def from_astra(proj_geom, vol_geom):
    """ASTRA's 3D geometry dicts (``cone``, ``cone_vec``, ``parallel3d``,
    ``parallel3d_vec``, as astra.create_proj_geom makes them; astra itself is
    not needed) as ``(vol, geom, detector_shape)``. ASTRA's units are gjp's
    millimetres. ASTRA stores projections as (rows, views, cols): pass
    ``np.transpose(data, (1, 0, 2))`` to gjp, which stores (views, rows, cols)."""
    kind = proj_geom.get("type")
    try:
        shape = (int(proj_geom["DetectorRowCount"]), int(proj_geom["DetectorColCount"]))
    except KeyError as e:
        raise ValueError(f"ASTRA proj_geom lacks {e.args[0]}") from None
    vol = _astra_volume(vol_geom)
    if kind in ("cone_vec", "parallel3d_vec"):
        cls = ConeVec if kind == "cone_vec" else Parallel3dVec
        return vol, cls(proj_geom["Vectors"], shape), shape
    if kind not in ("cone", "parallel3d"):
        raise ValueError(f"ASTRA proj_geom type must be cone, cone_vec, parallel3d or parallel3d_vec, got {kind!r}")
    angles = np.atleast_1d(np.asarray(proj_geom["ProjectionAngles"], dtype=np.float64))
    du, dv = float(proj_geom["DetectorSpacingX"]), float(proj_geom["DetectorSpacingY"])
    s, c, z = np.sin(angles), np.cos(angles), np.zeros_like(angles)
    u = [c * du, s * du, z]
    v = [z, z, z + dv]
    if kind == "cone":
        sod, odd = float(proj_geom["DistanceOriginSource"]), float(proj_geom["DistanceOriginDetector"])
        rows = np.stack([s * sod, -c * sod, z, -s * odd, c * odd, z, *u, *v], axis=1)
        return vol, ConeVec(rows, shape), shape
    rows = np.stack([s, -c, z, z, z, z, *u, *v], axis=1)
    return vol, Parallel3dVec(rows, shape), shape

