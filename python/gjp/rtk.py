"""RTK's ThreeDCircularProjectionGeometry as gjp cone_vec rows.

RTK rotates its gantry about the world y axis and places each view by its
source-to-isocentre and source-to-detector distances, detector offsets and
tilts. ``cone_vec_rows`` asks RTK's own matrices (not a formula copied here)
where each view's source and detector pixels lie. Needs only numpy and an
RTK geometry object: itk is imported by the caller (this file is also loaded
by scripts/make-rtk-circular-geometry.py, which runs without gjp installed).
"""
import numpy as np


def cone_vec_rows(geometry, detector_shape, pixel_spacing, detector_origin):
    """One cone_vec row per view of ``geometry``: source, the centre of the
    ``detector_shape = (rows, cols)`` image whose pixel (0, 0) lies at
    ``detector_origin = (x, y)`` mm of RTK's projection coordinates, u (next
    column, ``pixel_spacing[0]`` mm along RTK's x) and v (next row,
    ``pixel_spacing[1]`` mm along RTK's y). The image's direction is taken as
    the identity, as RTK's own projection stacks have it."""
    import itk  # the caller has it: its geometry is an itk object

    rows, cols = (int(n) for n in detector_shape)
    sx, sy = (float(s) for s in pixel_spacing)
    ox, oy = (float(o) for o in detector_origin)
    centre = np.array([ox + 0.5 * (cols - 1) * sx, oy + 0.5 * (rows - 1) * sy, 0.0, 1.0])
    out = []
    for k in range(len(geometry.GetGantryAngles())):
        m = itk.array_from_matrix(geometry.GetProjectionCoordinatesToFixedSystemMatrix(k))
        source = np.array(list(geometry.GetSourcePosition(k)))[:3]
        out.append(np.concatenate([source, (m @ centre)[:3], m[:3, 0] * sx, m[:3, 1] * sy]))
    return np.array(out, dtype=np.float64)
