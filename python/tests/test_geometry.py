"""Geometry: ASTRA's dicts and RTK's geometry against the CLI and RTK's own projector."""
import math

import numpy as np
import pytest

import gjp
from conftest import relative_l2, tilted_cone_rows, write_rows


def astra_cone(n_angles, sod, odd, pixel, rows, cols):
    # What astra.create_proj_geom('cone', ...) returns.
    return {"type": "cone", "DetectorSpacingX": pixel, "DetectorSpacingY": pixel, "DetectorRowCount": rows,
            "DetectorColCount": cols, "ProjectionAngles": np.linspace(0, 2 * np.pi, n_angles, endpoint=False),
            "DistanceOriginSource": sod, "DistanceOriginDetector": odd}


def astra_vol(nx, ny, nz, **window):
    # astra.create_vol_geom(ny, nx, nz, ...): GridColCount is x.
    g = {"GridColCount": nx, "GridRowCount": ny, "GridSliceCount": nz}
    if window:
        g["option"] = window
    return g


def test_astra_cone_is_the_benchmark_scene():
    vol, geom, det = gjp.scene("S64")
    # S64: SOD = 32 / sin 5 deg, SDD = 2 SOD, pixel 2 SDD tan 5 deg / 64 (docs/conventions.md).
    sod = 32 / math.sin(math.radians(5))
    pixel = 4 * sod * math.tan(math.radians(5)) / 64
    avol, ageom, adet = gjp.from_astra(astra_cone(360, sod, sod, pixel, 64, 64), astra_vol(64, 64, 64))
    assert adet == det == (64, 64) and avol == vol
    np.testing.assert_allclose(ageom.vectors, geom.vectors, rtol=0, atol=1e-9)
    np.testing.assert_allclose(gjp.circular_cone(360, sod, 2 * sod, pixel).vectors, geom.vectors, atol=1e-9)


def test_astra_volume_window():
    vol, _, _ = gjp.from_astra(astra_cone(4, 100, 100, 1, 8, 8),
                               astra_vol(10, 20, 5, WindowMinX=-10, WindowMaxX=10, WindowMinY=0, WindowMaxY=10,
                                         WindowMinZ=-1, WindowMaxZ=4))
    assert vol.shape == (10, 20, 5)
    assert vol.voxel_size == (2.0, 0.5, 1.0)
    assert vol.offset == (0.0, 5.0, 1.5)
    assert vol.array_shape == (5, 20, 10)


def test_astra_tilted_cone_vec_round_trips_through_the_cli(cli, tmp_path):
    rows = tilted_cone_rows(12, sod=80.0, sdd=160.0, pixel=1.5, tilt_degrees=20)
    proj_geom = {"type": "cone_vec", "DetectorRowCount": 40, "DetectorColCount": 44, "Vectors": rows}
    vol, geom, det = gjp.from_astra(proj_geom, astra_vol(32, 36, 28))
    x = gjp.shepp_logan(vol)
    y = gjp.Projector(vol, geom, det)(x)
    x.tofile(tmp_path / "x.raw")
    write_rows(tmp_path / "rows.txt", rows)
    cli("project", "--geometry", tmp_path / "rows.txt", "--geometry-type", "cone_vec", "--detector-shape", "40,44",
        "--volume-shape", "32,36,28", "--volume", tmp_path / "x.raw", "--out", tmp_path / "y.raw", "--backend", "cpu")
    expected = np.fromfile(tmp_path / "y.raw", dtype=np.float32).reshape(12, 40, 44)
    assert relative_l2(y, expected) <= 1e-6
    # And against the exact integrals of the same phantom (a tilted scan: the
    # generic form). At 32 voxels the phantom's thin ellipsoids are barely
    # resolved: 0.09 here, against about 1 for a wrong geometry.
    assert relative_l2(y, gjp.analytic(vol, geom, det)) < 0.12


def test_astra_parallel3d_against_exact_line_integrals():
    angles = np.linspace(0, np.pi, 9, endpoint=False)
    proj_geom = {"type": "parallel3d", "DetectorSpacingX": 1.0, "DetectorSpacingY": 1.0, "DetectorRowCount": 40,
                 "DetectorColCount": 48, "ProjectionAngles": angles}
    vol, geom, det = gjp.from_astra(proj_geom, astra_vol(40, 40, 36))
    assert isinstance(geom, gjp.Parallel3dVec) and geom.n_views == 9
    y = gjp.Projector(vol, geom, det)(gjp.shepp_logan(vol))
    assert relative_l2(y, gjp.analytic(vol, geom, det)) < 0.06


def test_astra_bad_dicts():
    with pytest.raises(ValueError, match="type must be cone"):
        gjp.from_astra({"type": "fanflat", "DetectorRowCount": 1, "DetectorColCount": 1}, astra_vol(4, 4, 4))
    with pytest.raises(ValueError, match="GridSliceCount"):
        gjp.from_astra(astra_cone(4, 100, 100, 1, 8, 8), {"GridColCount": 4, "GridRowCount": 4})


def test_rtk_tilted_scan_against_rtks_joseph_projector(cli, tmp_path):
    itk = pytest.importorskip("itk", reason="itk-rtk not installed (pip install itk-rtk)")
    from itk import RTK as rtk

    n, rows, cols, views = 32, 36, 40, 10
    geometry = rtk.ThreeDCircularProjectionGeometry.New()
    for k in range(views):
        geometry.AddProjection(200.0, 400.0, k * 36.0, 1.5, -1.0, 3.0, 5.0)  # offsets (mm), tilts (degrees)
    spacing, origin = (1.6, 1.6), (-0.5 * (cols - 1) * 1.6 + 0.3, -0.5 * (rows - 1) * 1.6 - 0.2)

    image = itk.Image[itk.F, 3]
    volume = image.New()
    volume.SetRegions([n, n, n])
    volume.SetSpacing([1.0, 1.0, 1.0])
    volume.SetOrigin([-0.5 * (n - 1)] * 3)
    volume.Allocate()
    vol, geom, det = gjp.from_rtk(geometry, (rows, cols), spacing, origin, volume=volume)
    assert det == (rows, cols) and vol.shape == (n, n, n) and vol.offset == (0.0, 0.0, 0.0)
    x = gjp.shepp_logan(vol)
    itk.array_view_from_image(volume)[:] = x

    stack = image.New()
    stack.SetRegions([cols, rows, views])
    stack.SetSpacing([spacing[0], spacing[1], 1.0])
    stack.SetOrigin([origin[0], origin[1], 0.0])
    stack.Allocate()
    stack.FillBuffer(0.0)
    joseph = rtk.JosephForwardProjectionImageFilter[image, image].New()
    joseph.SetInput(0, stack)
    joseph.SetInput(1, volume)
    joseph.SetGeometry(geometry)
    joseph.Update()
    expected = itk.array_from_image(joseph.GetOutput())  # (views, rows, cols)
    y = gjp.Projector(vol, geom, det)(x)
    # RTK's Joseph filter computes gjp-lin's operator (docs/results/speed.md).
    assert relative_l2(y, expected) < 1e-5
    # And the CLI, given the same rows, agrees with the package.
    x.tofile(tmp_path / "x.raw")
    write_rows(tmp_path / "rows.txt", geom.vectors)
    cli("project", "--geometry", tmp_path / "rows.txt", "--geometry-type", "cone_vec", "--detector-shape",
        f"{rows},{cols}", "--volume-shape", f"{n},{n},{n}", "--volume", tmp_path / "x.raw", "--out",
        tmp_path / "y.raw", "--backend", "cpu")
    assert relative_l2(y, np.fromfile(tmp_path / "y.raw", dtype=np.float32).reshape(views, rows, cols)) <= 1e-6
