"""3-D renders of HDF5 snapshots with pyvista: filling-factor-coloured cut views like the
paper's porosity-rendered images (figs. size_illus and porosityimage).

Headless: pyvista renders off screen through EGL on Mesa's software renderer (no X, no
GPU); we select VTK's EGL window before pyvista loads unless the user chose one.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .. import io


def _pyvista():
    if not os.environ.get("VTK_DEFAULT_OPENGL_WINDOW"):
        os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
    pv = io.import_pyvista()
    pv.OFF_SCREEN = True
    return pv


def render_snapshot(path, out_png, name=-1, cut: bool = True, clim=(0.15, 0.6),
                    window_size=(900, 600), point_size: float | None = None,
                    cmap: str = "viridis", title: str | None = None,
                    half_height: float | None = None, scalar_bar: bool = True) -> dict:
    """Render one snapshot of ``path`` (HDF5 written by io.SnapshotWriter) to ``out_png``.

    Particles coloured by filling factor phi; with ``cut`` only the half y <= 0 is drawn and
    viewed from +y, so the cut face through the collision axis (z) shows the interior.
    ``half_height`` [m]: half the height of the view (parallel projection), so several
    renders share one scale; default: the snapshot's own extent.  Returns dict(path, time
    [s], half_height [m], window_size)."""
    pv = _pyvista()
    cloud = io.load_snapshot(path, name)
    if cut:
        keep = np.asarray(cloud.points)[:, 1] <= 1e-9
        cloud = cloud.extract_points(keep, adjacent_cells=False)
    d = io.read_snapshot(path, name)
    pts = d["position"]
    extent = float(np.ptp(pts, axis=0).max())
    half = float(half_height or 0.55 * extent)
    from scipy.spatial import cKDTree
    spacing = float(np.median(cKDTree(pts).query(pts, k=2)[0][:, 1])) if len(pts) > 1 else 1.0
    pl = pv.Plotter(off_screen=True, window_size=list(window_size))
    pl.set_background("white")
    pl.add_points(cloud, scalars="phi", cmap=cmap, clim=list(clim),
                  render_points_as_spheres=True,
                  point_size=point_size or max(2.0, 0.45 * window_size[1] * spacing / half),
                  show_scalar_bar=scalar_bar,
                  scalar_bar_args=dict(title="filling factor", color="black", vertical=True))
    c = pts.mean(axis=0)
    pl.camera_position = [(c[0], c[1] + 3.0 * extent, c[2]), tuple(c), (1.0, 0.0, 0.0)]
    pl.camera.parallel_projection = True
    pl.reset_camera()
    pl.camera.parallel_scale = half
    if title:
        pl.add_text(title, font_size=10, color="black")
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    pl.screenshot(str(out))
    pl.close()
    return dict(path=out, time=d["time"], half_height=half, window_size=tuple(window_size))


def snapshot_extent(path, name=-1) -> float:
    """Largest extent [m] of a snapshot's particle positions."""
    return float(np.ptp(io.read_snapshot(path, name)["position"], axis=0).max())


def initial_inset(ax, path, half_height, aspect, clim, cmap, scale=1 / 3):
    """The bodies at t = 0 (the snapshot file's first frame), the cut half y <= 0 seen
    like the render, in an inset in the top left corner of ``ax`` at ``scale`` times the
    panel's scale (the inset spans the panel's window of 2 ``half_height`` by ``aspect``
    times that)."""
    d = io.read_snapshot(path, 0)
    x = d["position"]
    spacing = float(np.cbrt(np.ptp(x, axis=0).prod() / max(len(x), 1)))
    cut = (x[:, 1] <= 0.0) & (x[:, 1] > -1.5 * spacing)
    ins = ax.inset_axes([0.0, 1.0 - scale, scale, scale])
    c = x.mean(axis=0)
    ins.scatter(x[cut, 2], x[cut, 0], c=d["phi"][cut], s=0.4, cmap=cmap, vmin=clim[0],
                vmax=clim[1], linewidths=0)
    ins.set_xlim(c[2] - aspect * half_height, c[2] + aspect * half_height)
    ins.set_ylim(c[0] - half_height, c[0] + half_height)
    ins.set_xticks([])
    ins.set_yticks([])
    for sp in ins.spines.values():
        sp.set_edgecolor("0.6")
    ins.text(0.5, 0.02, f"t = 0 (×{scale:.2g})", transform=ins.transAxes, ha="center",
             va="bottom", fontsize=7)
    return ins


def panels_figure(paths, titles, name=-1, clim=(0.15, 0.6), cmap="viridis",
                  bar_cm: float = 5.0, inset: float | None = 1 / 3, **kw):
    """Render several snapshot files side by side into one matplotlib Figure at one common
    scale (the largest snapshot fills its panel), each with its time and a ``bar_cm`` scale
    bar, the bodies at t = 0 in an inset at ``inset`` times that scale (None: none), and one
    colour bar of the filling factor for all panels.  Missing files (None) are drawn as an
    empty panel saying so."""
    import tempfile

    import matplotlib as mpl
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt
    have = [p for p in paths if p is not None]
    half = 0.55 * max(snapshot_extent(p, name) for p in have) if have else None
    fig, axes = plt.subplots(1, len(paths), figsize=(4.0 * len(paths) + 1.2, 3.6))
    axes = np.atleast_1d(axes)
    with tempfile.TemporaryDirectory() as tmp:
        for k, (ax, path, title) in enumerate(zip(axes, paths, titles)):
            ax.set_axis_off()
            ax.set_title(title, fontsize=10)
            if path is None:
                ax.text(0.5, 0.5, "no snapshot at this tier", ha="center", va="center")
                continue
            r = render_snapshot(path, Path(tmp) / f"{k}.png", name=name, clim=clim, cmap=cmap,
                                half_height=half, scalar_bar=False, **kw)
            img = mpimg.imread(r["path"])
            ax.imshow(img)
            h_px, w_px = img.shape[:2]
            bar_px = bar_cm / 100.0 / (2.0 * r["half_height"]) * h_px
            x0, y0 = 0.06 * w_px, 0.93 * h_px
            ax.plot([x0, x0 + bar_px], [y0, y0], color="k", lw=2.5)
            ax.text(x0 + 0.5 * bar_px, y0 - 0.03 * h_px, f"{bar_cm:g} cm", ha="center",
                    va="bottom", fontsize=9)
            ax.text(0.97 * w_px, 0.06 * h_px, f"t = {r['time']:.3f} s", ha="right", va="top",
                    fontsize=9)
            if inset:
                initial_inset(ax, path, r["half_height"], w_px / h_px, clim, cmap, inset)
    sm = mpl.cm.ScalarMappable(norm=mpl.colors.Normalize(*clim), cmap=cmap)
    fig.colorbar(sm, ax=list(axes), fraction=0.025, pad=0.02, label="filling factor φ")
    return fig
