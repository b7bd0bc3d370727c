"""gjp.compile: a scene's own projector, loaded back with library=."""
import numpy as np

import gjp
from conftest import relative_l2


def test_compiled_scene_library_matches_the_builtin(tmp_path):
    vol, geom, det = gjp.scene("S32")
    builtin = gjp.Projector(vol, geom, det)
    directory = gjp.compile((vol, geom, det), tmp_path / "s32")
    assert (tmp_path / "s32" / "manifest.json").exists()
    own = gjp.Projector(vol, geom, det, library=directory)
    x = gjp.shepp_logan(vol)
    assert relative_l2(own(x), builtin(x)) <= 1e-6
    rng = np.random.default_rng(2)
    y = rng.random(own.projection_shape(), dtype=np.float32)
    np.testing.assert_allclose(own.T(y), builtin.T(y), rtol=1e-5, atol=1e-5 * float(np.abs(builtin.T(y)).max()))
