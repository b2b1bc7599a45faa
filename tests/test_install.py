"""The package as a user installs it: a wheel (not the editable checkout) that ships every
subpackage and its data, declares every library it imports, and runs its CLI and API from
outside the checkout."""
from __future__ import annotations

import ast
import importlib.metadata as md
import os
import re
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SUBCOMMANDS = ("run", "sweep", "compare", "baseline", "check", "book", "bisect")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of the sources (a build leaves build/ behind)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / f, src / f)
    shutil.copytree(ROOT / "porosph", src / "porosph",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                          "--no-build-isolation", "-q", "-w", str(tmp), str(src)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return next(tmp.glob("porosph-*.whl"))


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    """A fresh venv with the wheel installed (--no-deps); the third-party libraries come from
    this environment's site-packages, appended after the venv's own (so the installed
    porosph, never the checkout, is the one imported)."""
    env = tmp_path_factory.mktemp("venv") / "env"
    venv.create(env, with_pip=True)
    py = env / "bin" / "python"
    purelib = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    site = subprocess.run([str(py), "-c", purelib], capture_output=True, text=True,
                          check=True).stdout.strip()
    ours = [p for p in sys.path if p.endswith("site-packages")]
    Path(site, "zz_host_libraries.pth").write_text("\n".join(ours) + "\n")
    out = subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "-q", str(wheel)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return env


def _run(env: Path, args, cwd: Path, **extra_env):
    e = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "POROSPH_DATA")}
    e.update(extra_env)
    return subprocess.run(args, cwd=cwd, env=e, capture_output=True, text=True, timeout=600)


def test_wheel_ships_every_subpackage_and_the_tables(wheel):
    import porosph
    from porosph import replication as rp
    assert rp.PUBLISHED.parent == Path(porosph.__file__).parent
    names = set(zipfile.ZipFile(wheel).namelist())
    pkgs = sorted(str(p.parent.relative_to(ROOT)) for p in (ROOT / "porosph").rglob("__init__.py"))
    assert len(pkgs) >= 2
    for p in pkgs:
        assert f"{p}/__init__.py" in names, f"the wheel lacks {p}"
    for f in ("runs.csv", "fits.csv", "appendix.csv", "reference.json"):
        assert f"porosph/published/{f}" in names


def _imported_libraries() -> set[str]:
    """Top-level names of the third-party modules porosph imports anywhere."""
    own = {"porosph"} | set(sys.stdlib_module_names)
    found = set()
    for f in (ROOT / "porosph").rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return found - own - {"IPython"}  # IPython: optional, guarded (book display helpers)


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_imported_library_is_declared(wheel):
    meta = zipfile.ZipFile(wheel).read(next(n for n in zipfile.ZipFile(wheel).namelist()
                                            if n.endswith(".dist-info/METADATA"))).decode()
    declared = {_norm(re.split(r"[\s\[<>=!~;(]", line.split(":", 1)[1].strip())[0])
                for line in meta.splitlines() if line.startswith("Requires-Dist:")}
    dists = md.packages_distributions()
    missing = {m: dists.get(m, [m]) for m in _imported_libraries()
               if not any(_norm(d) in declared for d in dists.get(m, [m]))}
    assert not missing, f"imported but not declared in pyproject.toml: {missing}"


def test_installed_cli_and_api_run_outside_the_checkout(installed, tmp_path):
    bin_ = installed / "bin"
    where = _run(installed, [str(bin_ / "python"), "-c", "import porosph; print(porosph.__file__)"],
                 tmp_path)
    assert where.returncode == 0, where.stderr
    assert str(installed) in where.stdout and str(ROOT) not in where.stdout
    for cmd in ((), *((c,) for c in SUBCOMMANDS)):
        out = _run(installed, [str(bin_ / "porosph"), *cmd, "--help"], tmp_path)
        assert out.returncode == 0 and "usage" in out.stdout, (cmd, out.stderr[-2000:])
    out = _run(installed, [str(bin_ / "porosph"), "compare", "--tier", "x4"], tmp_path,
               POROSPH_DATA=str(ROOT / "data"))
    assert out.returncode == 0, out.stderr[-2000:]
    assert re.search(r"\d+/\d+", out.stdout)
    api = ("from porosph import replication as rp; from porosph.scenes import collision; "
           "from porosph.run.simulation import run_collision; import porosph; "
           "print(len(rp.published_runs()), float(porosph.compressive_strength(0.35)))")
    out = _run(installed, [str(bin_ / "python"), "-c", api], tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    n, sigma = out.stdout.split()
    assert int(n) == 163 and abs(float(sigma) - 260.0) < 1e-9


def test_installed_book_refuses_in_one_line_without_a_checkout(installed, tmp_path):
    out = _run(installed, [str(installed / "bin" / "porosph"), "book"], tmp_path)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "checkout" in out.stderr
