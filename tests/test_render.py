"""Headless pyvista renders of HDF5 snapshots (EGL, no X server, no GPU)."""
import numpy as np
import pytest

pytest.importorskip("pyvista")


def test_snapshot_renders_a_coloured_cut_view(tmp_path):
    import matplotlib.image as mpimg
    from porosph import io
    from porosph.render import render_snapshot
    from porosph.scenes import collision
    from porosph.simulation import run_collision
    path = tmp_path / "s.h5"
    run_collision(collision(0.04, 0.02, 0.35, 5.0, 0.008), t_end=0.004, snapshot_path=path,
                  snapshot_interval=0.002, progress=False)
    assert len(io.snapshot_names(path)) >= 2
    assert path.with_suffix(".xdmf").read_text().count("<Grid Name=\"step_") >= 2
    out = render_snapshot(path, tmp_path / "s.png", window_size=(300, 200))
    img = mpimg.imread(out)[..., :3]
    assert img.shape[:2] == (200, 300)
    coloured = np.abs(img - img.mean(axis=2, keepdims=True)).max(axis=2) > 0.1
    assert coloured.sum() > 500  # particles drawn in colour on the white background
