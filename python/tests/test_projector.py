"""gjp.Projector against the CLI, the exact line integrals and its own transpose."""
import threading

import numpy as np
import pytest

import gjp
from conftest import relative_l2


@pytest.fixture(scope="module")
def s64():
    return gjp.scene("S64")


@pytest.mark.parametrize("model", ["gjp-lin", "gjp-spl", "pencil", "pencil-2x2"])
def test_projections_equal_the_cli(cli, tmp_path, s64, model):
    vol, geom, det = s64
    x = gjp.shepp_logan(vol)
    x.tofile(tmp_path / "x.raw")
    cli("project", "--scene", "S64", "--volume", tmp_path / "x.raw", "--projector", model, "--backend", "cpu",
        "--out", tmp_path / "y.raw")
    expected = np.fromfile(tmp_path / "y.raw", dtype=np.float32).reshape(360, 64, 64)
    y = gjp.Projector(vol, geom, det, model=model)(x)
    assert y.shape == (360, 64, 64) and y.dtype == np.float32
    assert relative_l2(y, expected) <= 1e-6


@pytest.mark.parametrize("model,bound", [("gjp-lin", 0.05), ("gjp-spl", 0.05), ("pencil", 0.06)])
def test_projections_against_exact_line_integrals(s64, model, bound):
    # S64's relative l2 errors against 8 x 8 exact rays per pixel (docs/results/accuracy.md):
    # about 0.035 for the GJP models, 0.045 for the pencil beam.
    vol, geom, det = s64
    views = list(range(0, 360, 30))
    sub = gjp.ConeVec(geom.vectors[views])
    exact = gjp.analytic(vol, sub, det)
    y = gjp.Projector(vol, geom, det, model=model).forward(gjp.shepp_logan(vol), views=views)
    assert relative_l2(y, exact) < bound


@pytest.mark.parametrize("model", ["gjp-lin", "gjp-spl", "pencil"])
def test_transpose_is_the_adjoint(s64, model):
    vol, geom, det = s64
    P = gjp.Projector(vol, geom, det, model=model)
    rng = np.random.default_rng(7)
    x = rng.random(P.volume_shape, dtype=np.float32)
    y = rng.random(P.projection_shape(), dtype=np.float32)
    lhs = np.dot(P(x).ravel().astype(np.float64), y.ravel())
    rhs = np.dot(x.ravel().astype(np.float64), P.T(y).ravel())
    assert abs(lhs - rhs) <= 1e-5 * abs(lhs)
    assert P.T.T is P


def test_views_in_two_runs_equal_one(s64):
    vol, geom, det = s64
    P = gjp.Projector(vol, geom, det)
    x = gjp.shepp_logan(vol)
    whole = P(x)
    k = 137
    first, rest = P.forward(x, views=range(k + 1)), P.forward(x, views=range(k + 1, 360))
    np.testing.assert_array_equal(np.concatenate([first, rest]), whole)
    np.testing.assert_array_equal(P.forward(x, views=[300, 5]), whole[[300, 5]])


def test_out_arrays_are_written_in_place(s64):
    vol, geom, det = s64
    P = gjp.Projector(vol, geom, det)
    x = gjp.shepp_logan(vol)
    out = np.full(P.projection_shape(4), np.nan, dtype=np.float32)
    assert P.forward(x, out=out, views=[0, 1, 2, 3]) is out
    np.testing.assert_array_equal(out, P(x)[:4])
    # A contiguous slice of a larger buffer: its memory, not a copy.
    big = np.zeros((10, 64, 64), dtype=np.float32)
    P.forward(x, out=big[3:7], views=[0, 1, 2, 3])
    np.testing.assert_array_equal(big[3:7], out)
    assert not big[:3].any() and not big[7:].any()
    back = np.full(P.volume_shape, np.nan, dtype=np.float32)
    assert P.backward(out, out=back, views=[0, 1, 2, 3]) is back
    np.testing.assert_array_equal(back, P.backward(out, views=[0, 1, 2, 3]))


def test_two_threads_share_one_projector(s64):
    vol, geom, det = s64
    P = gjp.Projector(vol, geom, det)
    rng = np.random.default_rng(3)
    xs = [rng.random(P.volume_shape, dtype=np.float32) for _ in range(2)]
    serial = [P(x) for x in xs]
    results = [None, None]

    def work(i):
        results[i] = P(xs[i])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r, s in zip(results, serial):
        np.testing.assert_array_equal(r, s)


def test_bad_inputs_raise_value_errors(s64):
    vol, geom, det = s64
    P = gjp.Projector(vol, geom, det)
    x = gjp.shepp_logan(vol)
    with pytest.raises(ValueError, match="float32"):
        P(x.astype(np.float64))
    with pytest.raises(ValueError, match=r"shape \(64, 64, 64\), got \(64, 64, 10\)"):
        P(np.ascontiguousarray(x[:, :, :10]))
    with pytest.raises(ValueError, match="C-contiguous"):
        P(np.asfortranarray(x))
    with pytest.raises(ValueError, match="C-contiguous"):
        P(x[:, :, ::-1])
    with pytest.raises(ValueError, match="numpy or torch"):
        P(x.tolist())
    with pytest.raises(ValueError, match=r"out must have shape \(360, 64, 64\)"):
        P(x, out=np.empty((360, 64, 63), np.float32))
    with pytest.raises(ValueError, match="view 360 is not in the scene's 360 views"):
        P.forward(x, views=[360])
    with pytest.raises(ValueError, match="views is empty"):
        P.forward(x, views=[])
    with pytest.raises(gjp.Error, match="zero-length u"):
        gjp.Projector(vol, gjp.ConeVec(np.zeros((3, 12))), det)
    rows = geom.vectors.copy()
    rows[5, 0] = np.nan
    with pytest.raises(ValueError, match="view 5 holds NaN"):
        gjp.ConeVec(rows)
    with pytest.raises(ValueError, match="model"):
        gjp.Projector(vol, geom, det, model="no-such-model")
    with pytest.raises(ValueError, match="detector_shape"):
        gjp.Projector(vol, gjp.ConeVec(geom.vectors), None)
    with pytest.raises(ValueError, match="shape must be three positive"):
        gjp.VolumeGeometry((64, 0, 64))
