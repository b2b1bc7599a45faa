"""Result records (JSON, written atomically) and HDF5 snapshots with an XDMF index.

A snapshot file holds one group per output time (``/step_000042``) with positions,
velocities, filling factor, pressure, deviatoric stress, fragment id and body id.  The
``.xdmf`` file written beside it describes every group as a point cloud so that ParaView
(and pyvista through VTK's XDMF reader) opens the time series directly; :func:`load_snapshot`
returns a ``pyvista.PolyData`` when pyvista is installed.
"""
from __future__ import annotations

import fcntl
import json
import os
import subprocess
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import __version__


def git_commit(path: str | os.PathLike | None = None) -> str:
    """Commit of the source tree (with '-dirty' if modified), or 'unknown'."""
    here = Path(path or __file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5)
        if rev.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True, timeout=5)
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance() -> dict:
    import numba
    return dict(package="porosph", version=__version__, git_commit=git_commit(),
                numba=numba.__version__, numba_threads=int(numba.get_num_threads()))


def _default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")


def dumps(record: dict) -> str:
    return json.dumps(record, indent=2, sort_keys=False, default=_default, allow_nan=True)


#: Temporary files are named ".<target name>.<random>.part": hidden, and matched by no
#: reader's glob ("*.json", "*.npz"), so a write killed half-way is never read as a result.
TEMP_SUFFIX = ".part"


class DamagedFile(ValueError):
    """A record, checkpoint or baseline that cannot be read as one (named in the message)."""


class Busy(ValueError):
    """Another process holds the lock of a run, checkpoint or record."""


def _temp_beside(path: Path):
    return tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMP_SUFFIX, dir=path.parent)


def _write_atomic(path, write) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _temp_beside(path)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a record is for everyone to read
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_json_atomic(path: str | os.PathLike, record: dict) -> Path:
    """Write JSON so that a reader never sees a partial file: temp file + fsync + rename."""
    return _write_atomic(path, lambda f: f.write(dumps(record).encode()))


def write_npz_atomic(path: str | os.PathLike, arrays: dict) -> Path:
    """np.savez under a unique temporary name, then rename (two writers never share it)."""
    return _write_atomic(path, lambda f: np.savez(f, **arrays))


def remove_stale_temps(directory, older_than_s: float = 60.0, lock_for=None) -> int:
    """Delete temporary files a killed writer left in ``directory``; returns how many.

    ``lock_for(target_name)``: the lock file its writers hold (see :func:`exclusive`); a
    temporary whose lock is free has no live writer and goes at once.  Without it, only
    temporaries older than ``older_than_s`` go (a live write takes milliseconds)."""
    d = Path(directory)
    if not d.is_dir():
        return 0
    now = time.time()
    gone = 0
    for p in d.glob(f".*{TEMP_SUFFIX}"):
        target = p.name[1:].rsplit(".", 2)[0]  # ".<target>.<random>.part"
        try:
            if lock_for is not None:
                with exclusive(lock_for(target), f"{target}"):
                    p.unlink(missing_ok=True)
            elif now - p.stat().st_mtime > older_than_s:
                p.unlink()
            else:
                continue
            gone += 1
        except (Busy, FileNotFoundError):
            pass
    return gone


def read_json(path) -> dict:
    with open(path) as f:
        return json.load(f)


def read_json_object(path, what: str = "file") -> dict:
    """A JSON object from ``path``; a missing, truncated or non-object file raises
    :class:`DamagedFile` naming it."""
    try:
        with open(path) as f:
            obj = json.load(f)
    except FileNotFoundError:
        raise DamagedFile(f"{what} {path} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DamagedFile(f"{what} {path} is damaged: {type(e).__name__}: {e}") from None
    if not isinstance(obj, dict):
        raise DamagedFile(f"{what} {path} is damaged: a JSON {type(obj).__name__}, not an "
                          "object")
    return obj


@contextmanager
def exclusive(path, what: str):
    """Hold an exclusive lock on ``path`` (a lock file beside the thing it guards) for the
    block; another holder raises :class:`Busy` at once.  The kernel drops the lock when its
    process dies, so a killed run never leaves a stale lock behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    f = open(path, "a+")
    try:
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            # the holder removes the file when done: a lock on a removed file is no lock
            if not path.exists() or os.stat(path).st_ino != os.fstat(f.fileno()).st_ino:
                raise BlockingIOError
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "?"
            raise Busy(f"{what} is in use by another process (pid {holder}; lock "
                       f"{path})") from None
        f.seek(0)
        f.truncate()
        f.write(str(os.getpid()))
        f.flush()
        try:
            yield path
        finally:
            path.unlink(missing_ok=True)  # while still locked: no debris left behind
    finally:
        f.close()


class SnapshotWriter:
    """Append snapshots to one HDF5 file and keep its XDMF index up to date."""

    FIELDS = ("velocity", "phi", "pressure", "stress_deviator", "fragment", "body", "pid")

    def __init__(self, path: str | os.PathLike):
        import h5py  # local: optional dependency for runs without snapshots

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._h5 = h5py.File(self.path, "w")
        self._entries = []
        self.last_step = None

    def write(self, step: int, t: float, P, p, fragment, rho_s: float) -> None:
        order = np.argsort(P.pid)
        g = self._h5.create_group(f"step_{step:07d}")
        g.attrs["time"] = t
        g["position"] = P.x[order]
        g["velocity"] = P.v[order]
        g["phi"] = (P.rho / rho_s)[order]
        g["pressure"] = p[order]
        g["stress_deviator"] = P.s[order]
        g["fragment"] = np.asarray(fragment)[order].astype(np.int32)
        g["body"] = P.body[order].astype(np.int32)
        g["pid"] = P.pid[order]
        self._h5.flush()
        self.last_step = step
        self._entries.append((g.name, t, P.n))
        self._write_xdmf()

    def _write_xdmf(self) -> None:
        write_xdmf(self.path, self._entries)

    def close(self) -> None:
        if self._h5:
            self._h5.close()
            self._h5 = None


def write_xdmf(path, entries) -> None:
    """Write (atomically) the XDMF index of snapshot file ``path``; ``entries``: (group name,
    time, particle count) per snapshot.  ParaView and pyvista open the .xdmf."""
    path = Path(path)
    fn = path.name
    grids = []
    for name, t, n in entries:
        attrs = []
        for fld, ncomp, typ in (("velocity", 3, "Vector"), ("phi", 1, "Scalar"),
                                ("pressure", 1, "Scalar"), ("stress_deviator", 6, "Matrix"),
                                ("fragment", 1, "Scalar"), ("body", 1, "Scalar")):
            nt = "Int" if fld in ("fragment", "body") else "Float"
            prec = 4 if nt == "Int" else 8
            dims = f"{n} {ncomp}" if ncomp > 1 else f"{n}"
            attrs.append(
                f'        <Attribute Name="{fld}" AttributeType="{typ}" Center="Node">\n'
                f'          <DataItem Dimensions="{dims}" NumberType="{nt}" '
                f'Precision="{prec}" Format="HDF">{fn}:{name}/{fld}</DataItem>\n'
                f'        </Attribute>')
        grids.append(
            f'      <Grid Name="{name[1:]}" GridType="Uniform">\n'
            f'        <Time Value="{t:.9g}"/>\n'
            f'        <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>\n'
            f'        <Geometry GeometryType="XYZ">\n'
            f'          <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" '
            f'Format="HDF">{fn}:{name}/position</DataItem>\n'
            f'        </Geometry>\n' + "\n".join(attrs) + "\n      </Grid>")
    xml = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
           '    <Grid Name="porosph" GridType="Collection" CollectionType="Temporal">\n'
           + "\n".join(grids) + "\n    </Grid>\n  </Domain>\n</Xdmf>\n")
    tmp = path.with_suffix(".xdmf.tmp")
    tmp.write_text(xml)
    os.replace(tmp, path.with_suffix(".xdmf"))


def reindex_snapshot(path) -> None:
    """Rebuild the XDMF index from the HDF5 file itself (e.g. after renaming it)."""
    import h5py
    with h5py.File(path, "r") as f:
        entries = [(f"/{k}", float(f[k].attrs["time"]), len(f[k]["pid"])) for k in sorted(f)]
    write_xdmf(path, entries)


def snapshot_names(path) -> list:
    import h5py
    with h5py.File(path, "r") as f:
        return sorted(f.keys())


def read_snapshot(path, name: str | int = -1) -> dict:
    """Arrays of one snapshot (by group name or index) plus its time."""
    import h5py
    with h5py.File(path, "r") as f:
        keys = sorted(f.keys())
        key = keys[name] if isinstance(name, int) else name
        g = f[key]
        out = {k: g[k][()] for k in g.keys()}
        out["time"] = float(g.attrs["time"])
        out["name"] = key
    return out


def import_pyvista():
    """pyvista, imported without the IProgress warning its tqdm.auto import prints in a
    notebook without ipywidgets (progress bars are not used here)."""
    import warnings
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="IProgress not found")
        import pyvista
    return pyvista


def load_snapshot(path, name: str | int = -1):
    """A snapshot as ``pyvista.PolyData`` (points + all fields as point data)."""
    pv = import_pyvista()
    d = read_snapshot(path, name)
    cloud = pv.PolyData(d["position"])
    for k, val in d.items():
        if isinstance(val, np.ndarray) and k != "position" and len(val) == len(d["position"]):
            cloud.point_data[k] = val
    cloud.field_data["time"] = [d["time"]]
    return cloud
