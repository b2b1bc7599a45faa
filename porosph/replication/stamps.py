"""The numbers a book page shows, recorded so that a test can recompute them."""
from __future__ import annotations




def book_summary(res: dict, configs) -> dict:
    """The numbers a book page shows: agreement counts and each configuration's brackets."""
    s = res["summary"]
    keep = ("tier", "physics_version", "distinct_simulated", "distinct_agree",
            "configs_with_both", "configs_inside_bracket")
    return dict({k: s[k] for k in keep},
                configs=[{k: c[k] for k in ("phi", "R_t_cm", "R_p_cm", "published", "ours")}
                         for c in configs])


def book_stamp(res: dict, configs) -> None:
    """Record the page's numbers (book.emit_stamp) so that a test can recompute them from
    the committed records and fail when book and records differ."""
    from ..book import emit_stamp
    emit_stamp("book", book_summary(res, configs))
