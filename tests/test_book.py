"""The book builds from the executed notebooks without warnings and shows its figures."""
import shutil

import pytest

pytest.importorskip("papermill")
pytest.importorskip("jupyter_book")


def test_book_builds_with_figures(tmp_path):
    from porosph.report import book
    tmp_book = tmp_path / "book"
    shutil.copytree(book.BOOK, tmp_book, ignore=shutil.ignore_patterns("_build"))
    names = book.chapters(tmp_book)
    assert names, "the table of contents lists no chapter"
    changed = []
    for name in names:
        out = book.execute(name, out_dir=tmp_book / "chapters")
        assert out.exists()
        if out.read_bytes() != (book.BOOK / "chapters" / f"{name}.ipynb").read_bytes():
            changed.append(name)
    # a rebuild on the committed records rewrites every chapter byte for byte (git clean)
    assert not changed, f"re-executed chapters differ from the committed ones: {changed}"
    html = book.build(tmp_book)  # -W: any warning fails the build
    for name in names:
        page = (html / "chapters" / f"{name}.html").read_text()
        assert "<img" in page, f"chapter {name} has no figure"
    imgs = list((html / "_images").glob("*.png"))
    assert imgs and all(p.stat().st_size > 5000 for p in imgs)


def test_committed_chapters_are_executed():
    import nbformat
    from porosph.report import book
    for name in book.chapters():
        nb = nbformat.read(book.BOOK / "chapters" / f"{name}.ipynb", as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert all(c.get("execution_count") for c in code), f"{name} is not executed"
        assert any({"parameters", "injected-parameters"} & set(c.get("metadata", {}).get(
            "tags", [])) for c in code), f"{name} has no parameters cell"


def test_book_numbers_match_the_committed_records():
    """Every chapter's book stamp equals what compare() computes now from the committed
    records: the book never shows numbers the records do not support."""
    import nbformat
    from porosph.report import book
    from porosph import replication as rp
    stamps = 0
    for name in book.chapters():
        nb = nbformat.read(book.BOOK / "chapters" / f"{name}.ipynb", as_version=4)
        for shown in book.stamps(nb, "book"):
            res = rp.compare(shown["tier"], physics_version=shown["physics_version"])
            keys = {(c["phi"], c["R_t_cm"], c["R_p_cm"]) for c in shown["configs"]}
            conf = [c for c in res["configs"] if (c["phi"], c["R_t_cm"], c["R_p_cm"]) in keys]
            assert book.book_summary(res, conf) == shown, name
            stamps += 1
    assert stamps >= 1


def test_verdict_page_matches_the_committed_records():
    """The verdict chapter's table equals what porosph.report.verdict computes from the records."""
    import nbformat
    from porosph.report import book
    from porosph.report import verdict as vd
    nb = nbformat.read(book.BOOK / "chapters" / "verdict.ipynb", as_version=4)
    shown = book.stamps(nb, "verdict")
    assert shown, "the verdict page records no verdict stamp"
    for s in shown:
        ver = s["physics_version"]
        assert vd.stamp_payload(vd.claims(ver), ver) == s


def test_pages_hide_code_and_parameters():
    import nbformat
    from porosph.report import book
    for name in book.chapters():
        nb = nbformat.read(book.BOOK / "chapters" / f"{name}.ipynb", as_version=4)
        for c in nb.cells:
            if c.cell_type == "code":
                tags = set(c.metadata.get("tags", []))
                assert tags & {"hide-input", "remove-cell"}, (name, c.source[:60])


def test_pages_show_each_caption_once_and_no_myst_comment_cuts_a_sentence():
    """A caption is Markdown output only (never also a raw string value), and no Markdown
    line begins with '%' (MyST reads it as a comment and drops the line)."""
    import nbformat
    from porosph.report import book
    for name in book.chapters():
        nb = nbformat.read(book.BOOK / "chapters" / f"{name}.ipynb", as_version=4)
        for c in nb.cells:
            if c.cell_type == "markdown":
                assert not any(line.lstrip().startswith("%")
                               for line in c.source.splitlines()), (name, c.source[:60])
            for o in c.get("outputs", []):
                text = o.get("data", {}).get("text/plain", "")
                assert not text.lstrip("'\"").startswith("**Figure"), (name, text[:60])
    for md in book.BOOK.glob("*.md"):
        assert not any(line.lstrip().startswith("%") for line in md.read_text().splitlines()), md


def test_front_page_headline_matches_the_committed_records():
    """The three headline lines on the front page are the verdict's, recomputed from the
    records (porosph book rewrites them; run it after the records change)."""
    from porosph.report import book
    from porosph.report import verdict as vd
    text = (book.BOOK / "intro.md").read_text()
    lines = vd.headline(vd.claims())
    assert len(lines) == 3
    assert vd.headline_block(lines) in text
    assert text.index(vd.HEADLINE_START) < text.index("## ")  # before the first section
    assert book.headline_text(text, "X") != text


def test_a_chapter_re_executed_on_unchanged_records_is_the_committed_file(tmp_path):
    """Executing a chapter again rewrites it byte for byte (no clocks, absolute paths,
    object addresses or random table ids), so a rebuild leaves the checkout clean."""
    from porosph.report import book
    out = book.execute("verdict", out_dir=tmp_path)
    committed = book.BOOK / "chapters" / "verdict.ipynb"
    assert out.read_bytes() == committed.read_bytes()


def test_verdict_rules():
    from porosph import replication as rp
    from porosph.report import verdict as vd
    paper = rp.Bracket(12.0, 12.5)
    assert vd.threshold_verdict(rp.Bracket(11.0, 12.1), paper) == vd.REPRODUCED
    assert vd.threshold_verdict(rp.Bracket(10.0, 11.0), paper) == vd.PARTLY  # 10.5 vs 12.25
    assert vd.threshold_verdict(rp.Bracket(18.0, 20.0), paper) == vd.NOT
    assert vd.threshold_verdict(rp.Bracket(12.0, None), paper) == vd.MISSING
    assert vd.trend_verdict([1, 2, 3], [5, 6, 9]) == vd.REPRODUCED
    assert vd.trend_verdict([1, 0.5, 3], [5, 6, 9]) == vd.PARTLY
    assert vd.trend_verdict([3, 2, 1], [5, 6, 9]) == vd.NOT
    assert (vd.share_verdict(8, 10), vd.share_verdict(1, 10), vd.share_verdict(0, 10)) == (
        vd.REPRODUCED, vd.PARTLY, vd.NOT)


@pytest.mark.skipif(not __import__("os").path.exists("/usr/bin/chromium"),
                    reason="Debian chromium not installed (make test installs it with apt)")
def test_built_book_shows_its_figures_in_a_browser(tmp_path):
    """Headless Chromium loads every chapter's images (naturalWidth > 0), shows the
    headline on the front and verdict pages, lays out no table wider than the page at
    1280 px, and screenshots a chapter page with figures on it (not a blank page)."""
    import matplotlib.image as mpimg
    import numpy as np

    from porosph.report import book
    tmp_book = tmp_path / "book"
    shutil.copytree(book.BOOK, tmp_book, ignore=shutil.ignore_patterns("_build"))
    html = book.build(tmp_book)
    res = book.browser_check(html, screenshot=tmp_path / "page.png")
    assert set(res["pages"]) == {f"{p}.html" for p in ["intro", *book.pages(tmp_book)]}
    chapters = {f"chapters/{n}.html" for n in book.chapters(tmp_book)}
    for page, (loaded, total, bad) in res["pages"].items():
        assert loaded == total, (page, loaded, total)
        assert bad == 0, f"{page} shows {bad} error or warning outputs"
        if page in chapters:
            assert total >= 1, f"{page} has no figure"
    assert res["headline"]["intro.html"], "the front page does not show the headline"
    assert res["headline"]["chapters/verdict.html"]
    wide = {p: n for p, n in res["wide_tables"].items() if n}
    assert not wide, f"tables wider than the page at 1280 px: {wide}"
    img = mpimg.imread(res["screenshot"])[..., :3]
    coloured = np.abs(img - img.mean(axis=2, keepdims=True)).max(axis=2) > 0.1
    assert coloured.mean() > 0.002  # coloured figure content rendered on the page


def test_timestep_page_matches_the_committed_records():
    """The time-step chapter's table equals replication.timestep.vth_table() now."""
    import json

    import nbformat
    from porosph.report import book
    from porosph.replication import timestep as ts
    nb = nbformat.read(book.BOOK / "chapters" / "timestep.ipynb", as_version=4)
    shown = book.stamps(nb, "timestep")
    assert shown, "the time-step page records no stamp"
    assert shown[-1]["rows"] == json.loads(json.dumps(ts.vth_table()))
    assert shown[-1]["ladder"] == json.loads(json.dumps(ts.reference_ladder()))
    assert shown[-1]["six"] == json.loads(json.dumps(ts.six_configurations()))


def _page(name: str):
    import nbformat
    from porosph.report import book
    return nbformat.read(book.BOOK / "chapters" / f"{name}.ipynb", as_version=4)


def test_findings_boxes_match_the_committed_records():
    """The fidelity and performance boxes' numbers equal what the records give now."""
    import json

    from porosph.report import book
    from porosph.replication import timestep as ts
    from porosph.replication.studies import findings
    fid = book.stamps(_page("fidelity"), "fidelity")
    assert fid, "the fidelity page records no stamp"
    versions = tuple(r["physics_version"] for r in fid[-1]["findings"]["reference"])
    assert fid[-1]["findings"] == json.loads(json.dumps(findings.fidelity(versions)))
    assert fid[-1]["ladder"] == json.loads(json.dumps(
        [r for r in ts.reference_ladder() if r["physics_version"] in versions]))
    from porosph.replication import dissipation
    dis = book.stamps(_page("fidelity"), "dissipation")
    assert dis, "the fidelity page records no dissipation stamp"
    finer = dissipation.table(tier=dissipation.FINER_TIER)
    assert dis[-1] == json.loads(json.dumps(dict(rows=dissipation.table(), finer=finer,
                                                 drop=dissipation.drop_table())))
    sml = book.stamps(_page("fidelity_studies"), "smoothing_length")
    assert sml, "the studies page records no smoothing-length stamp"
    rows = dissipation.smoothing_length_series()
    assert sml[-1] == json.loads(json.dumps(dict(rows=rows,
                                                 pairs=dissipation.same_h_pairs(rows))))
    perf = book.stamps(_page("performance"), "performance")
    assert perf, "the performance page records no stamp"
    assert perf[-1] == json.loads(json.dumps(findings.performance()))


def page_size(nb) -> dict:
    """Words of prose (markdown cells and Markdown outputs), tables and figures of a page."""
    words = tables = figures = 0
    for c in nb.cells:
        if c.cell_type == "markdown":
            words += len(c.source.split())
        for o in c.get("outputs", []):
            d = o.get("data", {})
            words += len(d.get("text/markdown", "").split())
            tables += d.get("text/html", "").count("<table")
            figures += "image/png" in d
    return dict(words=words, tables=tables, figures=figures)


def test_findings_chapters_are_short():
    """The fidelity and performance chapters state findings: a box, 2-3 figures, at most
    four tables and 1,200 words (the studies in full are their appendix pages)."""
    for name in ("fidelity", "performance"):
        size = page_size(_page(name))
        assert size["words"] <= 1200, (name, size)
        assert size["tables"] <= 4, (name, size)
        assert 2 <= size["figures"] <= 3, (name, size)


def test_every_figure_has_a_caption():
    """Each figure a chapter draws is followed, in the same cell, by its "Figure n." caption."""
    from porosph.report import book
    for name in book.chapters():
        for i, c in enumerate(_page(name).cells):
            outs = c.get("outputs", [])
            figures = sum("image/png" in o.get("data", {}) for o in outs)
            captions = sum(o.get("data", {}).get("text/markdown", "").startswith("**Figure ")
                           for o in outs)
            assert figures <= captions, f"{name}, cell {i}: {figures} figures, {captions} captions"


def test_consecutive_prints_are_one_output_whatever_the_message_split():
    from porosph.report.book import coalesce_streams
    outs = [dict(output_type="stream", name="stdout", text="a\n"),
            dict(output_type="stream", name="stdout", text=["b\n", "c\n"]),
            dict(output_type="display_data", data={}),
            dict(output_type="stream", name="stdout", text="d\n"),
            dict(output_type="stream", name="stderr", text="e\n")]
    got = coalesce_streams(outs)
    assert [o.get("text") for o in got] == ["a\nb\nc\n", None, "d\n", "e\n"]


def test_verdict_page_systematic_range_matches_the_records():
    import json

    from porosph.report import book
    from porosph.replication import dissipation
    shown = book.stamps(_page("verdict"), "systematic_range")
    assert shown, "the verdict page records no systematic-range stamp"
    finer = dissipation.systematic_range(tier=dissipation.FINER_TIER)
    assert shown[-1] == json.loads(json.dumps(dict(rows=dissipation.systematic_range(),
                                                   finer=finer,
                                                   fall=dissipation.reference_fall())))


def test_verdict_page_paper_spacing_ladder_matches_the_records():
    import json

    from porosph.report import book
    from porosph.replication import paper_spacing
    shown = book.stamps(_page("verdict"), "paper_spacing_ladder")
    assert shown, "the verdict page records no paper-spacing ladder stamp"
    assert shown[-1] == json.loads(json.dumps(dict(rows=paper_spacing.ladder())))
