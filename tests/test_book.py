"""The book builds from the executed notebooks without warnings and shows its figures."""
import shutil

import pytest

pytest.importorskip("papermill")
pytest.importorskip("jupyter_book")


def test_book_builds_with_figures(tmp_path):
    from porosph import book
    tmp_book = tmp_path / "book"
    shutil.copytree(book.BOOK, tmp_book, ignore=shutil.ignore_patterns("_build"))
    names = book.chapters(tmp_book)
    assert names, "the table of contents lists no chapter"
    for name in names:
        out = book.execute(name, out_dir=tmp_book / "chapters")
        assert out.exists()
    html = book.build(tmp_book)  # -W: any warning fails the build
    for name in names:
        page = (html / "chapters" / f"{name}.html").read_text()
        assert "<img" in page, f"chapter {name} has no figure"
    imgs = list((html / "_images").glob("*.png"))
    assert imgs and all(p.stat().st_size > 5000 for p in imgs)


def test_committed_chapters_are_executed():
    import nbformat
    from porosph import book
    for name in book.chapters():
        nb = nbformat.read(book.BOOK / "chapters" / f"{name}.ipynb", as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert all(c.get("execution_count") for c in code), f"{name} is not executed"
        assert any(c.get("metadata", {}).get("tags") == ["parameters"] for c in code) or \
            any("injected-parameters" in c.get("metadata", {}).get("tags", []) for c in code)


def test_book_numbers_match_the_committed_records():
    """Every chapter's printed book-stamp equals what compare() computes now from the
    committed records: the book never shows numbers the records do not support."""
    import json

    import nbformat
    from porosph import book
    from porosph import replication as rp
    stamps = 0
    for name in book.chapters():
        nb = nbformat.read(book.BOOK / "chapters" / f"{name}.ipynb", as_version=4)
        for c in nb.cells:
            for o in c.get("outputs", []):
                for line in o.get("text", "").splitlines():
                    if not line.startswith("book-stamp: "):
                        continue
                    shown = json.loads(line[len("book-stamp: "):])
                    res = rp.compare(shown["tier"], physics_version=shown["physics_version"])
                    keys = {(c["phi"], c["R_t_cm"], c["R_p_cm"]) for c in shown["configs"]}
                    conf = [c for c in res["configs"]
                            if (c["phi"], c["R_t_cm"], c["R_p_cm"]) in keys]
                    assert rp.book_summary(res, conf) == shown, name
                    stamps += 1
    assert stamps >= 1
