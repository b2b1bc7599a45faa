"""Headless pyvista renders of HDF5 snapshots (EGL, no X server, no GPU)."""
import numpy as np
import pytest

pytest.importorskip("pyvista")


def test_snapshot_renders_a_coloured_cut_view(tmp_path):
    import matplotlib.image as mpimg
    from porosph import io
    from porosph.report.render import render_snapshot
    from porosph.scenes import collision
    from porosph.run.simulation import run_collision
    path = tmp_path / "s.h5"
    run_collision(collision(0.04, 0.02, 0.35, 5.0, 0.008), t_end=0.004, snapshot_path=path,
                  snapshot_interval=0.002, progress=False)
    assert len(io.snapshot_names(path)) >= 2
    assert path.with_suffix(".xdmf").read_text().count("<Grid Name=\"step_") >= 2
    out = render_snapshot(path, tmp_path / "s.png", window_size=(300, 200))
    assert out["time"] > 0 and out["half_height"] > 0
    img = mpimg.imread(out["path"])[..., :3]
    assert img.shape[:2] == (200, 300)
    coloured = np.abs(img - img.mean(axis=2, keepdims=True)).max(axis=2) > 0.1
    assert coloured.sum() > 500  # particles drawn in colour on the white background


def test_panels_share_one_scale(tmp_path):
    """Two snapshots of different size render at one scale: the smaller body covers fewer
    pixels, in proportion to its area on the cut."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    from porosph.report.render import render_snapshot, snapshot_extent
    from porosph.scenes import collision
    from porosph.run.simulation import run_collision
    paths = []
    for R in (0.06, 0.03):
        p = tmp_path / f"s{R}.h5"
        run_collision(collision(R, 0.02, 0.35, 1.0, 0.006), t_end=0.002, snapshot_path=p,
                      progress=False)
        paths.append(p)
    half = 0.55 * max(snapshot_extent(p) for p in paths)
    area = []
    for k, p in enumerate(paths):
        r = render_snapshot(p, tmp_path / f"{k}.png", window_size=(300, 300),
                            half_height=half, scalar_bar=False)
        img = mpimg.imread(r["path"])[..., :3]
        area.append((np.abs(img - img.mean(axis=2, keepdims=True)).max(axis=2) > 0.1).sum())
    assert 2.0 < area[0] / area[1] < 6.0  # about 3x the cut area (the target dominates)


def test_initial_inset_shows_the_start_at_a_third_of_the_scale(tmp_path):
    """The inset spans the panel's window (so it is drawn at 1/3 of the panel's scale) and
    holds the t = 0 particles of the cut half."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from porosph import io
    from porosph.report.render import initial_inset
    from porosph.scenes import collision
    from porosph.run.simulation import run_collision
    p = tmp_path / "s.h5"
    run_collision(collision(0.04, 0.02, 0.35, 1.0, 0.008), t_end=0.002, snapshot_path=p,
                  progress=False)
    fig, ax = plt.subplots()
    ins = initial_inset(ax, p, 0.05, 1.5, (0.15, 0.6), "viridis")
    assert ins.get_position().height == pytest.approx(ax.get_position().height / 3)
    lo, hi = ins.get_ylim()
    assert hi - lo == pytest.approx(0.1) and np.diff(ins.get_xlim())[0] == pytest.approx(0.15)
    x0 = io.read_snapshot(p, 0)["position"]
    n = len(ins.collections[0].get_offsets())
    assert 0 < n < len(x0)  # a slab of the cut half, not every particle
