"""Execute the notebooks with papermill into book/chapters and build the jupyter-book."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
BOOK = ROOT / "book"


def execute(name: str, out_dir: Path | None = None, parameters: dict | None = None) -> Path:
    """Run notebooks/<name>.ipynb with papermill into book/chapters/<name>.ipynb."""
    import papermill as pm
    out = (out_dir or BOOK / "chapters") / f"{name}.ipynb"
    out.parent.mkdir(parents=True, exist_ok=True)
    pm.execute_notebook(str(NOTEBOOKS / f"{name}.ipynb"), str(out), kernel_name="python3",
                        parameters=parameters or {}, cwd=str(ROOT), progress_bar=False)
    return out


def build(book: Path | None = None, warnings_as_errors: bool = True) -> Path:
    """jupyter-book build; returns the HTML directory.  Raises on failure or warning."""
    book = book or BOOK
    cmd = [str(Path(sys.executable).with_name("jupyter-book")), "build", str(book)]
    if warnings_as_errors:
        cmd += ["-W", "-n", "--keep-going"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"jupyter-book build failed:\n{r.stdout[-4000:]}\n{r.stderr[-4000:]}")
    return book / "_build" / "html"


def chapters(book: Path | None = None) -> list[str]:
    import yaml
    toc = yaml.safe_load(((book or BOOK) / "_toc.yml").read_text())
    return [Path(c["file"]).name for c in toc.get("chapters", [])]


def run_all(parameters: dict | None = None) -> Path:
    for name in chapters():
        execute(name, parameters=parameters)
    return build()
