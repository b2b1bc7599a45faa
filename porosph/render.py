"""3-D renders of HDF5 snapshots with pyvista: filling-factor-coloured cut views like the
paper's porosity-rendered images (figs. size_illus and porosityimage).

Headless: pyvista renders off screen through EGL on Mesa's software renderer (no X, no
GPU); we select VTK's EGL window before pyvista loads unless the user chose one.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from . import io


def _pyvista():
    if not os.environ.get("VTK_DEFAULT_OPENGL_WINDOW"):
        os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
    pv = io.import_pyvista()
    pv.OFF_SCREEN = True
    return pv


def render_snapshot(path, out_png, name=-1, cut: bool = True, clim=(0.15, 0.6),
                    window_size=(900, 600), point_size: float | None = None,
                    cmap: str = "viridis", title: str | None = None) -> Path:
    """Render one snapshot of ``path`` (HDF5 written by io.SnapshotWriter) to ``out_png``.

    Particles coloured by filling factor phi; with ``cut`` only the half y <= 0 is drawn and
    viewed from +y, so the cut face through the collision axis (z) shows the interior."""
    pv = _pyvista()
    cloud = io.load_snapshot(path, name)
    if cut:
        keep = np.asarray(cloud.points)[:, 1] <= 1e-9
        cloud = cloud.extract_points(keep, adjacent_cells=False)
    d = io.read_snapshot(path, name)
    pts = d["position"]
    extent = float(np.ptp(pts, axis=0).max())
    from scipy.spatial import cKDTree
    spacing = float(np.median(cKDTree(pts).query(pts, k=2)[0][:, 1])) if len(pts) > 1 else 1.0
    pl = pv.Plotter(off_screen=True, window_size=list(window_size))
    pl.set_background("white")
    pl.add_points(cloud, scalars="phi", cmap=cmap, clim=list(clim),
                  render_points_as_spheres=True,
                  point_size=point_size or max(2.0, 0.9 * window_size[1] * spacing / extent),
                  scalar_bar_args=dict(title="filling factor", color="black", vertical=True))
    c = pts.mean(axis=0)
    pl.camera_position = [(c[0], c[1] + 3.0 * extent, c[2]), tuple(c), (1.0, 0.0, 0.0)]
    pl.camera.parallel_projection = True
    pl.reset_camera()
    if title:
        pl.add_text(title, font_size=10, color="black")
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    pl.screenshot(str(out))
    pl.close()
    return out


def panels_figure(paths, titles, name=-1, **kw):
    """Render several snapshot files side by side into one matplotlib Figure (missing files,
    given as None, are drawn as an empty panel saying so)."""
    import tempfile

    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(paths), figsize=(4.2 * len(paths), 3.4))
    axes = np.atleast_1d(axes)
    with tempfile.TemporaryDirectory() as tmp:
        for k, (ax, path, title) in enumerate(zip(axes, paths, titles)):
            ax.set_axis_off()
            ax.set_title(title, fontsize=9)
            if path is None:
                ax.text(0.5, 0.5, "no snapshot at this tier", ha="center", va="center")
                continue
            out = render_snapshot(path, Path(tmp) / f"{k}.png", name=name, **kw)
            ax.imshow(mpimg.imread(out))
    fig.tight_layout()
    return fig
