"""Shared helpers: the gjp program installed with the package, raw files, errors."""
import os
import subprocess

import numpy as np
import pytest

import gjp


@pytest.fixture(scope="session")
def cli():
    """Runs the gjp program that came with the package; fails (never skips) when absent."""
    path = gjp.cli_path()
    assert os.path.exists(path), f"the package has no gjp program at {path}"

    def run(*args):
        r = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        assert r.returncode == 0, f"gjp {' '.join(map(str, args))} failed:\n{r.stderr}"
        return r

    return run


def relative_l2(test, reference):
    test, reference = np.asarray(test, np.float64), np.asarray(reference, np.float64)
    return float(np.linalg.norm(test - reference) / np.linalg.norm(reference))


def write_rows(path, rows):
    np.savetxt(path, np.asarray(rows), fmt="%.17g")


def tilted_cone_rows(n_views, sod, sdd, pixel, tilt_degrees, seed=1):
    """A circular scan about z with its detector tilted about two axes and the
    whole scan tipped out of the z axis (every row its own orientation)."""
    rng = np.random.default_rng(seed)

    def rot(axis, a):
        c, s = np.cos(a), np.sin(a)
        m = np.eye(3)
        i, j = [k for k in range(3) if k != axis]
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    tip = rot(0, np.radians(tilt_degrees)) @ rot(1, np.radians(0.5 * tilt_degrees))
    rows = []
    for k in range(n_views):
        t = 2 * np.pi * k / n_views
        spin = tip @ rot(2, t)
        src = spin @ np.array([0.0, -sod, 0.0])
        d = spin @ np.array([0.0, sdd - sod, 0.0])
        tilt = spin @ rot(1, np.radians(tilt_degrees)) @ rot(0, np.radians(rng.uniform(-2, 2)))
        u = tilt @ np.array([pixel, 0.0, 0.0])
        v = tilt @ np.array([0.0, 0.0, pixel])
        rows.append(np.concatenate([src, d, u, v]))
    return np.array(rows)
