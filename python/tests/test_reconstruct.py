"""gjp.reconstruct against the CLI and the phantom."""
import numpy as np
import pytest

import gjp
from conftest import relative_l2


@pytest.fixture(scope="module")
def s32():
    vol, geom, det = gjp.scene("S32")
    P = gjp.Projector(vol, geom, det)
    x = gjp.shepp_logan(vol)
    return P, x, P(x)


def test_sart_equals_the_cli(cli, tmp_path, s32):
    P, x, y = s32
    y.tofile(tmp_path / "y.raw")
    cli("reconstruct", "--scene", "S32", "--projections", tmp_path / "y.raw", "--algorithm", "sart",
        "--iterations", 1, "--backend", "cpu", "--out", tmp_path / "x.raw")
    expected = np.fromfile(tmp_path / "x.raw", dtype=np.float32).reshape(32, 32, 32)
    reports = []
    xr = gjp.reconstruct(P, y, "sart", iterations=1, callback=reports.append)
    assert relative_l2(xr, expected) <= 1e-6
    assert [r.iteration for r in reports] == [1] and reports[0].residual > 0


@pytest.mark.parametrize("algorithm,iterations,bound", [("sart", 2, 0.2), ("os-sart", 5, 0.25), ("sirt", 30, 0.35),
                                                        ("cgls", 10, 0.3), ("fdk", 1, 0.35)])
def test_reconstructions_approach_the_phantom(s32, algorithm, iterations, bound):
    P, x, y = s32
    reports = []
    xr = gjp.reconstruct(P, y, algorithm, iterations=iterations, callback=reports.append)
    assert relative_l2(xr, x) < bound
    if algorithm != "fdk":
        assert len(reports) == iterations
        residuals = [r.residual for r in reports]
        assert residuals[-1] < residuals[0] or iterations == 1


def test_cgls_residuals_never_grow(s32):
    P, _, y = s32
    reports = []
    gjp.reconstruct(P, y, "cgls", iterations=8, callback=reports.append)
    r = [q.residual for q in reports]
    assert all(b <= a * (1 + 1e-6) for a, b in zip(r, r[1:]))


def test_a_callback_that_raises_stops_the_run(s32):
    P, _, y = s32

    def stop(report):
        raise KeyboardInterrupt("stop after iteration %d" % report.iteration)

    with pytest.raises(KeyboardInterrupt, match="stop after iteration 1"):
        gjp.reconstruct(P, y, "sirt", iterations=50, callback=stop)


def test_bad_reconstruction_arguments(s32):
    P, _, y = s32
    with pytest.raises(ValueError, match="algorithm must be"):
        gjp.reconstruct(P, y, "art")
    with pytest.raises(ValueError, match="iterations must be >= 1"):
        gjp.reconstruct(P, y, "sirt", iterations=0)
    with pytest.raises(ValueError, match=r"projections must have shape \(360, 32, 32\)"):
        gjp.reconstruct(P, y[:10].copy(), "sirt")
    with pytest.raises(ValueError, match="filter|window|ram-lak"):
        gjp.reconstruct(P, y, "fdk", filter="box")
