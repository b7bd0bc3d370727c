"""gjp: the Generalized Joseph Projector (Dittmann 2016) for numpy and torch.

    import gjp
    vol, geom, detector = gjp.scene("S128")
    P = gjp.Projector(vol, geom, detector)          # model="gjp-lin", backend="cpu"
    x = gjp.shepp_logan(vol)
    y = P(x)                                        # (360, 128, 128) float32
    x_sart = gjp.reconstruct(P, y, "sart", iterations=1)

Conventions (axes, units, geometry rows): docs/conventions.md; the API:
docs/python.md. ``gjp.torch.Projector`` is the autograd version.
"""
from ._gjp import Error
from .geometry import ConeVec, Parallel3dVec, VolumeGeometry, circular_cone, from_astra, scene
from .projector import (IterationReport, Projector, analytic, cli_path, compile, models, reconstruct,
                        shepp_logan)


def from_rtk(geometry, detector_shape, pixel_spacing, detector_origin, volume=None):
    """An RTK ThreeDCircularProjectionGeometry and its projection image's size
    ``detector_shape = (rows, cols)``, ``pixel_spacing = (sx, sy)`` mm and
    ``detector_origin = (x, y)`` mm (pixel (0, 0)'s position, as
    image.GetOrigin()) as ``(vol, geom, detector_shape)``, through RTK's own
    matrices. ``volume``: a VolumeGeometry or an ITK image (its size, spacing
    and origin; identity direction); by default the cube of ``cols`` voxels
    that the detector sees at the isocentre (pixel size times SID / SDD)."""
    from . import rtk

    shape = (int(detector_shape[0]), int(detector_shape[1]))
    rows = rtk.cone_vec_rows(geometry, shape, pixel_spacing, detector_origin)
    if volume is None:
        magnified = min(float(s) for s in pixel_spacing) * (geometry.GetSourceToIsocenterDistances()[0] /
                                                            geometry.GetSourceToDetectorDistances()[0])
        volume = VolumeGeometry((shape[1],) * 3, magnified)
    elif not isinstance(volume, VolumeGeometry):
        size = [int(n) for n in volume.GetLargestPossibleRegion().GetSize()]
        spacing = [float(s) for s in volume.GetSpacing()]
        origin = [float(o) for o in volume.GetOrigin()]
        volume = VolumeGeometry(size, spacing, [origin[k] + 0.5 * (size[k] - 1) * spacing[k] for k in range(3)])
    return volume, ConeVec(rows, shape), shape


__all__ = ["ConeVec", "Error", "IterationReport", "Parallel3dVec", "Projector", "VolumeGeometry", "analytic",
           "circular_cone", "cli_path", "compile", "from_astra", "from_rtk", "models", "reconstruct", "scene",
           "shepp_logan"]
