"""studies.fragmenting_record: the finest fragmenting record with enough fragments."""
import pytest

from porosph.replication.studies import drop


def _rec(growth, n):
    return dict(status="ok", growth=growth, phi_histograms=dict(number=[n]))


@pytest.fixture
def records(monkeypatch):
    table = {}
    monkeypatch.setattr(drop, "load_records",
                        lambda t, physics_version=None: {"sc": table[t]} if t in table else {})
    return table


def test_the_finest_tier_with_enough_fragments_wins(records):
    records.update(x1=_rec(False, 3), x2=_rec(False, 25), x4=_rec(False, 40), x3=_rec(True, 1))
    t, v, r = drop.fragmenting_record("sc", versions=(3,))
    assert (t, drop.fragment_count(r)) == ("x2", 25)


def test_without_enough_fragments_the_most_fragments_win_finer_first(records):
    records.update(x1=_rec(False, 4), x2=_rec(False, 6), x4=_rec(False, 6))
    t, v, r = drop.fragmenting_record("sc", versions=(3,))
    assert t == "x2"


def test_a_scene_that_grows_everywhere_has_none(records):
    records.update(x1=_rec(True, 1), x4=_rec(True, 1))
    assert drop.fragmenting_record("sc", versions=(3,)) == (None, None, None)
