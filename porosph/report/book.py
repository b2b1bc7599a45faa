"""Execute the notebooks with papermill into book/chapters and build the jupyter-book."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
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


#: record field names as a reader reads them (units in brackets)
HEADERS = {
    "v_th": "v_th (m/s)", "v_grow": "fastest growth (m/s)", "v": "v (m/s)",
    "v_frag": "slowest fragmentation (m/s)", "err": "± (m/s)", "phi": "φ",
    "m1_mt": "m1/m_t", "m1_over_mt": "m1/m_t", "physics_version": "physics version",
    "n_particles": "particles", "phi_largest": "φ of the largest body", "m_t": "m_t (kg)",
    "m_p": "m_p (kg)", "t_decided": "decided at (s)", "t_end": "t_end (s)",
    "published": "paper", "config": "configuration",
}
#: trailing name parts that are units
UNITS = {"s": "s", "mm": "mm", "cm": "cm", "min": "min", "h": "h", "us": "µs", "ms": "ms",
         "percent": "%"}
#: name parts spelled as symbols
WORDS = {"phi": "φ", "mt": "m_t", "av": "AV", "abs": "|…|"}


def header(name) -> str:
    """A column name as a table header: a record field (snake_case) in words with its unit
    in brackets (``wall_run_median_s`` -> 'wall run median (s)'); a name already written
    for a reader (spaces, symbols, capitals after the first letter) is kept."""
    name = str(name)
    if name in HEADERS:
        return HEADERS[name]
    if " " in name or not name.isascii() or not name.replace("_", "").isalnum():
        return name
    for a, b in (("m1_over_mt", "m1/m_t"), ("m1_mt", "m1/m_t"), ("m2_mt", "m2/m_t")):
        if name.startswith(a + "_"):
            return f"{b} {header(name[len(a) + 1:])}"
    parts = name.split("_")
    unit = None
    if len(parts) > 2 and parts[-2] == "per" and parts[-1] in UNITS:  # updates_per_s
        parts = parts[:-2] + [f"per {UNITS[parts[-1]]}"]
    elif len(parts) > 1 and parts[-2] not in ("over", "vs") and parts[-1] in UNITS:
        unit = UNITS[parts[-1]]
        parts = parts[:-1]
    if parts[0] in ("R", "E", "m1", "m2", "v", "t") and len(parts) > 1:  # R_p, E_diss, ...
        parts = [f"{parts[0]}_{parts[1]}"] + parts[2:]
    words = [WORDS.get(p, p) for p in parts]
    text = " ".join(words).replace("|…| error", "|error|")
    return f"{text} ({unit})" if unit else text


def cell(x, digits: int) -> str:
    """One table value: '—' for missing, '±' for '+-', scientific notation below 0.01
    (so a 1e-5 rule is not shown as 0.000), ``digits`` decimals otherwise."""
    import math
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if isinstance(x, str):
        return x.replace("+-", "±")
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    if abs(x) >= 1e4 and float(x).is_integer():
        return f"{x:,.0f}"
    if isinstance(x, int):
        return str(x)
    if x != 0 and abs(x) < 0.01:
        return f"{x:.2e}"
    return f"{x:.{digits}f}"


def table(rows, digits: int = 3, columns=None, index: bool = False):
    """A results table for a book page: headers in words with units (:func:`header`),
    values by :func:`cell` (``digits`` decimals, '—' where missing, '±', scientific
    notation for small numbers), the index hidden unless ``index`` (a table whose rows are
    named by it, e.g. a transposed one).  ``rows``: a DataFrame or a list of dicts;
    ``columns``: their order (default: as given).  Returns a pandas Styler whose HTML id
    is a hash of the table's content, so re-executing a chapter with unchanged records
    rewrites it byte for byte."""
    import hashlib

    import numpy as np
    import pandas as pd
    df = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(list(rows))
    if columns is not None:
        df = df[list(columns)]
    df = df.rename(columns=header)
    key = hashlib.sha1(f"{digits}{index}{df.to_json(default_handler=str)}".encode())
    st = df.style.set_uuid("t" + key.hexdigest()[:10])
    st = st if index else st.hide(axis="index")
    return st.format(lambda x: cell(x.item() if isinstance(x, np.generic) else x, digits))


class Caption(str):
    """A figure caption (a str) that shows nothing when it is a cell's last value: the
    caption is displayed once, as Markdown, by :meth:`Figures.caption`."""

    def _ipython_display_(self):
        pass


class Figures:
    """Numbered figure captions of one chapter: ``caption(text)`` shows "**Figure n.**
    text" below the figure just drawn (Markdown in a notebook, a line elsewhere) and
    returns that string (a :class:`Caption`, not shown again as the cell's value)."""

    def __init__(self):
        self.n = 0

    def caption(self, text: str) -> str:
        self.n += 1
        out = Caption(f"**Figure {self.n}.** {text}")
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


#: papermill's per-run metadata: clocks, which differ on every execution
RUN_CLOCKS = ("start_time", "end_time", "duration")


def coalesce_streams(outputs: list) -> list:
    """Outputs with each run of consecutive same-stream outputs joined into one."""
    out = []
    for o in outputs:
        prev = out[-1] if out else None
        if (o.get("output_type") == "stream" and prev is not None
                and prev.get("output_type") == "stream" and prev.get("name") == o.get("name")):
            prev["text"] = "".join(prev["text"]) + "".join(o["text"])
        else:
            out.append(o)
    return out


def tidy(path: Path) -> None:
    """Book pages show results first: code inputs collapsed (hide-input), the parameters
    cells (papermill's included) left out of the HTML.  Execution clocks are dropped and
    consecutive stream outputs merged (how prints are split into messages depends on
    timing), so a chapter re-executed on unchanged records is rewritten byte for byte."""
    import nbformat
    nb = nbformat.read(path, as_version=4)
    for meta in [nb.metadata.get("papermill", {})] + [c.metadata.get("papermill", {})
                                                      for c in nb.cells]:
        for k in RUN_CLOCKS:
            meta.pop(k, None)
    pm = nb.metadata.get("papermill")
    if pm is not None:  # relative, and the chapter's place: the same in every checkout
        pm["input_path"] = f"notebooks/{path.name}"
        pm["output_path"] = f"book/chapters/{path.name}"
    for c in nb.cells:
        c.metadata.pop("execution", None)
        if c.cell_type != "code":
            continue
        c.outputs = coalesce_streams(c.get("outputs", []))
        for o in c.outputs:  # an object's address: new on every execution
            plain = o.get("data", {}).get("text/plain")
            if isinstance(plain, str) and re.fullmatch(r"<.* at 0x[0-9a-f]+>", plain):
                o["data"]["text/plain"] = re.sub(r" at 0x[0-9a-f]+>$", ">", plain)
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
    from ..checks import requires
    if not (NOTEBOOKS.is_dir() and (BOOK / "_config.yml").exists()):
        raise ValueError(f"porosph book builds the book of a porosph checkout: no notebooks/ "
                         f"and book/_config.yml beside the package ({ROOT}); run it in a "
                         "clone of the repository")
    requires("porosph book", "book", *BOOK_MODULES)


def headline_text(text: str, block: str) -> str:
    """A page's text with its headline block (porosph.report.verdict markers) replaced by
    ``block``; a page without the markers is refused."""
    from .verdict import HEADLINE_END, HEADLINE_START
    a, b = text.find(HEADLINE_START), text.find(HEADLINE_END)
    if a < 0 or b < a:
        raise ValueError(f"no headline markers ({HEADLINE_START} ... {HEADLINE_END}) "
                         "on the front page")
    return text[:a] + block + text[b + len(HEADLINE_END):]


def write_headline(page: Path | None = None) -> str:
    """Write the verdict's three-line headline (from the committed records) into the front
    page between its markers; returns the block."""
    from . import verdict
    page = page or BOOK / "intro.md"
    block = verdict.headline_block(verdict.headline(verdict.claims()))
    new = headline_text(page.read_text(), block)
    if new != page.read_text():
        page.write_text(new)
    return block


def run_all(parameters: dict | None = None) -> Path:
    check_book_sources()
    write_headline()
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
    // laid out at the page width: tables wider than the article column
    const fr = document.createElement("iframe");
    fr.style.width = "1280px"; fr.style.height = "900px";
    await new Promise(res => { fr.onload = res; fr.src = p; document.body.appendChild(fr); });
    const d = fr.contentDocument;
    const col = d.querySelector("article") || d.querySelector("main") || d.body;
    const limit = col.getBoundingClientRect().right + 2;
    // a table wider than the column, or a cell whose content is clipped (runs into the next)
    const wide = [...d.querySelectorAll("table")].filter(
      t => t.getBoundingClientRect().right > limit || t.scrollWidth > t.clientWidth + 2
           || [...t.querySelectorAll("td, th")].some(c => c.scrollWidth > c.clientWidth + 1)).length;
    const head = d.body.innerText.includes("Judged at the finest spacing") ? 1 : 0;
    fr.remove();
    lines.push(`${p} ${ok}/${srcs.length} ${bad} ${wide} ${head}`);
  }
  document.getElementById("out").textContent = "IMGCHECK\\n" + lines.join("\\n") + "\\nEND";
})();
</script></body></html>"""


def browser_check(html: Path | None = None, chromium: str = "/usr/bin/chromium",
                  screenshot: Path | None = None, page: str = "chapters/verdict.html") -> dict:
    """Open the built book in headless Chromium over a localhost server: every page is
    loaded, its images counted as loaded in the browser (naturalWidth > 0) and its error or
    warning (stderr) outputs counted; laid out at 1280 px, the tables wider than the
    article column are counted, and whether the verdict headline shows; one page (the
    verdict) is screenshotted.  Returns {'pages': {page: (loaded, total, error_outputs)},
    'wide_tables': {page: n}, 'headline': {page: bool}, 'screenshot': path}."""
    import functools
    import http.server
    import re
    import tempfile
    import threading

    html = Path(html or BOOK / "_build" / "html")
    import yaml
    src = html.parents[1]  # html is <book>/_build/html
    root = yaml.safe_load((src / "_toc.yml").read_text())["root"]
    names = [f"{p}.html" for p in [root, *pages(src)]]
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
            wide, head = {}, {}
            for line in m.group(1).splitlines():
                name, frac, bad, w, hd = line.rsplit(" ", 4)
                a, b = frac.split("/")
                res[name] = (int(a), int(b), int(bad))
                wide[name], head[name] = int(w), bool(int(hd))
            shot = Path(screenshot or html / "_screenshot.png")
            subprocess.run([chromium, *flags, f"--screenshot={shot}", "--window-size=1280,2400",
                            "--virtual-time-budget=10000", f"{base}/{page}"],
                           capture_output=True, text=True, timeout=180)
    finally:
        srv.shutdown()
        check.unlink(missing_ok=True)
    return dict(pages=res, wide_tables=wide, headline=head,
                screenshot=shot if shot.exists() else None)


def json_list(items) -> str:
    import json
    return json.dumps(list(items))
