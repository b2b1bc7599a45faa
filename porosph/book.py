"""Execute the notebooks with papermill into book/chapters and build the jupyter-book."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
BOOK = ROOT / "book"

#: MIME type of the page stamps: kept in the executed notebook for the tests, not rendered
STAMP_MIME = "application/vnd.porosph.stamp+json"


def emit_stamp(kind: str, payload: dict) -> None:
    """Record a page's numbers (``kind``: 'book' or 'verdict') in the executed notebook so
    that a test can recompute them from the committed records; outside a notebook, print
    them as one ``<kind>-stamp: {...}`` line."""
    try:
        from IPython import get_ipython
        from IPython.display import display
        shell = get_ipython()
    except ImportError:
        shell = None
    if shell is None:
        print(f"{kind}-stamp: " + json.dumps(payload, sort_keys=True))
        return
    display({STAMP_MIME: dict(kind=kind, payload=payload)}, raw=True)


def table(rows, digits: int = 3, columns=None, index: bool = False):
    """A results table for a book page: ``digits`` decimals, "—" where a value is missing
    (None or NaN), the index hidden unless ``index`` (a table whose rows are named by it,
    e.g. a transposed one).  ``rows``: a DataFrame or a list of dicts; ``columns``: their
    order (default: as given).  Returns a pandas Styler."""
    import pandas as pd
    df = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(list(rows))
    if columns is not None:
        df = df[list(columns)]
    st = df.style if index else df.style.hide(axis="index")
    return st.format(precision=digits, na_rep="—")


class Figures:
    """Numbered figure captions of one chapter: ``caption(text)`` shows "**Figure n.**
    text" below the figure just drawn (Markdown in a notebook, a line elsewhere) and
    returns that string."""

    def __init__(self):
        self.n = 0

    def caption(self, text: str) -> str:
        self.n += 1
        out = f"**Figure {self.n}.** {text}"
        try:
            from IPython import get_ipython
            from IPython.display import Markdown, display
            shell = get_ipython()
        except ImportError:
            shell = None
        if shell is None:
            print(out)
        else:
            display(Markdown(out))
        return out


def tiers_text(summary: dict | None = None, series=(), marker: str = "open markers") -> str:
    """What a figure's points are: "ours at x4 (10.4 mm, v3, open markers); x3 (7.8 mm,
    v3, 5 configurations, 23 runs); ..." from a compare() summary and the further tiers'
    series (replication.tier_series, near_threshold_series or row_series)."""
    parts = []
    if summary is not None:
        parts.append(f"ours at {summary['tier']} ({summary['spacing_mm']:.1f} mm, "
                     f"v{summary['physics_version']}, {marker})")
    for s in series:
        what = []
        for key, noun in (("configs", "configuration"), ("pairs", "configuration"),
                          ("rows", "table row")):
            if key in s:
                k = len(s[key])
                what.append(f"{k} {noun}{'s' if k != 1 else ''}")
        if "runs" in s:
            what.append(f"{s['runs']} run{'s' if s['runs'] != 1 else ''}")
        parts.append(f"{s['tier']} ({s['spacing_mm']:.1f} mm, v{s['physics_version']}"
                     + "".join(f", {w}" for w in what) + ")")
    if not parts:
        return "no runs of ours"
    return parts[0] + ("; further tiers: " + "; ".join(parts[1:]) if len(parts) > 1 else "")


def book_summary(res: dict, configs) -> dict:
    """The numbers a book page shows (from a replication.compare result): agreement counts
    and each configuration's brackets."""
    s = res["summary"]
    keep = ("tier", "physics_version", "distinct_simulated", "distinct_agree",
            "configs_with_both", "configs_inside_bracket")
    return dict({k: s[k] for k in keep},
                configs=[{k: c[k] for k in ("phi", "R_t_cm", "R_p_cm", "published", "ours")}
                         for c in configs])


def book_stamp(res: dict, configs) -> None:
    """Record the page's numbers (emit_stamp) so that a test can recompute them from the
    committed records and fail when book and records differ."""
    emit_stamp("book", book_summary(res, configs))


def stamps(nb, kind: str) -> list[dict]:
    """The stamps of ``kind`` an executed notebook (nbformat node) holds."""
    out = []
    for c in nb.cells:
        for o in c.get("outputs", []):
            d = o.get("data", {}).get(STAMP_MIME)
            if d is not None and d["kind"] == kind:
                out.append(d["payload"])
            for line in o.get("text", "").splitlines():
                if line.startswith(f"{kind}-stamp: "):
                    out.append(json.loads(line[len(kind) + 8:]))
    return out


def tidy(path: Path) -> None:
    """Book pages show results first: code inputs collapsed (hide-input), the parameters
    cells (papermill's included) left out of the HTML."""
    import nbformat
    nb = nbformat.read(path, as_version=4)
    for c in nb.cells:
        if c.cell_type != "code":
            continue
        tags = list(c.metadata.get("tags", []))
        want = "remove-cell" if {"parameters", "injected-parameters"} & set(tags) else \
            "hide-input"
        if want not in tags:
            c.metadata["tags"] = tags + [want]
    nbformat.write(nb, path)


def execute(name: str, out_dir: Path | None = None, parameters: dict | None = None) -> Path:
    """Run notebooks/<name>.ipynb with papermill into book/chapters/<name>.ipynb."""
    import papermill as pm
    out = (out_dir or BOOK / "chapters") / f"{name}.ipynb"
    out.parent.mkdir(parents=True, exist_ok=True)
    pm.execute_notebook(str(NOTEBOOKS / f"{name}.ipynb"), str(out), kernel_name="python3",
                        parameters=parameters or {}, cwd=str(ROOT), progress_bar=False)
    tidy(out)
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


def pages(book: Path | None = None) -> list[str]:
    """Every page of the table of contents (path under the book, no suffix), in order."""
    import yaml
    toc = yaml.safe_load(((book or BOOK) / "_toc.yml").read_text())
    return [c["file"] for c in toc.get("chapters", [])]


def chapters(book: Path | None = None) -> list[str]:
    """The notebook chapters (book/chapters/<name>.ipynb, executed from notebooks/)."""
    return [Path(p).name for p in pages(book) if p.startswith("chapters/")]


BOOK_MODULES = ("papermill", "nbformat", "pandas", "yaml", "jupyter_book", "ipykernel")


def check_book_sources() -> None:
    """Refuse, in one line, to build where the book cannot be built: its notebooks and
    jupyter-book folder come with a clone of the repository, not with an installed wheel,
    and its tools with the ``book`` extra."""
    from .checks import requires
    if not (NOTEBOOKS.is_dir() and (BOOK / "_config.yml").exists()):
        raise ValueError(f"porosph book builds the book of a porosph checkout: no notebooks/ "
                         f"and book/_config.yml beside the package ({ROOT}); run it in a "
                         "clone of the repository")
    requires("porosph book", "book", *BOOK_MODULES)


def run_all(parameters: dict | None = None) -> Path:
    check_book_sources()
    for name in chapters():
        execute(name, parameters=parameters)
    return build()


CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]

_IMGCHECK = """<!doctype html><html><body><pre id="out">pending</pre><script>
(async () => {
  const pages = %s;
  const lines = [];
  for (const p of pages) {
    const html = await (await fetch(p)).text();
    const doc = new DOMParser().parseFromString(html, "text/html");
    const srcs = [...doc.querySelectorAll("img")].map(i => new URL(i.getAttribute("src"), new URL(p, location.href)).href);
    let ok = 0;
    await Promise.all(srcs.map(s => new Promise(res => {
      const im = new Image();
      im.onload = () => { if (im.naturalWidth > 0) ok++; res(); };
      im.onerror = () => res();
      im.src = s;
    })));
    const bad = doc.querySelectorAll(".stderr, .output.error, .traceback, .output_error").length;
    lines.push(`${p} ${ok}/${srcs.length} ${bad}`);
  }
  document.getElementById("out").textContent = "IMGCHECK\\n" + lines.join("\\n") + "\\nEND";
})();
</script></body></html>"""


def browser_check(html: Path | None = None, chromium: str = "/usr/bin/chromium",
                  screenshot: Path | None = None, page: str = "chapters/verdict.html") -> dict:
    """Open the built book in headless Chromium over a localhost server: every page is
    loaded, its images counted as loaded in the browser (naturalWidth > 0) and its error or
    warning (stderr) outputs counted; one page (the verdict) is screenshotted.
    Returns {'pages': {page: (loaded, total, error_outputs)}, 'screenshot': path}."""
    import functools
    import http.server
    import re
    import tempfile
    import threading

    html = Path(html or BOOK / "_build" / "html")
    names = [f"{p}.html" for p in pages(html.parents[1])]  # html is <book>/_build/html
    check = html / "_imgcheck.html"
    check.write_text(_IMGCHECK % json_list(names))
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    handler = functools.partial(Quiet, directory=str(html))
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{srv.server_address[1]}"
    try:
        with tempfile.TemporaryDirectory() as prof:
            flags = CHROMIUM_FLAGS + [f"--user-data-dir={prof}"]
            r = subprocess.run([chromium, *flags, "--virtual-time-budget=20000", "--dump-dom",
                                f"{base}/_imgcheck.html"], capture_output=True, text=True,
                               timeout=180)
            m = re.search(r"IMGCHECK\n(.*?)\nEND", r.stdout, re.S)
            if not m:
                raise RuntimeError(f"image check did not finish:\n{r.stdout[-2000:]}\n"
                                   f"{r.stderr[-2000:]}")
            res = {}
            for line in m.group(1).splitlines():
                name, frac, bad = line.rsplit(" ", 2)
                a, b = frac.split("/")
                res[name] = (int(a), int(b), int(bad))
            shot = Path(screenshot or html / "_screenshot.png")
            subprocess.run([chromium, *flags, f"--screenshot={shot}", "--window-size=1280,2400",
                            "--virtual-time-budget=10000", f"{base}/{page}"],
                           capture_output=True, text=True, timeout=180)
    finally:
        srv.shutdown()
        check.unlink(missing_ok=True)
    return dict(pages=res, screenshot=shot if shot.exists() else None)


def json_list(items) -> str:
    import json
    return json.dumps(list(items))
