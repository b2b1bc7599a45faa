"""The dissipation study's run control: bad jobs refused before any run, seeds from the
frozen setting's records, variants that are valid settings of the base version."""
import pytest

from porosph.physics import frozen_settings
from porosph.replication import dissipation as d
from porosph.replication.published import Bracket, Scenario


def test_every_variant_is_a_valid_setting_changing_one_field():
    base = frozen_settings(d.BASE_VERSION)
    for name, over in d.VARIANTS.items():
        st = frozen_settings(d.BASE_VERSION, **over)
        changed = [k for k in base.__dict__ if getattr(st, k) != getattr(base, k)]
        assert sorted(changed) == sorted(over), name
        if name not in d.COMBINED:
            assert len(changed) == 1, name


def test_a_combined_variant_is_exactly_the_union_of_its_parts():
    for name, parts in d.COMBINED.items():
        union = {}
        for p in parts:
            assert p not in d.COMBINED and not set(d.VARIANTS[p]) & set(union), (name, p)
            union.update(d.VARIANTS[p])
        assert d.VARIANTS[name] == union, name


def test_unknown_jobs_are_refused_before_any_run(monkeypatch):
    ran = []
    monkeypatch.setattr(d, "_job", lambda job: ran.append(job))
    with pytest.raises(ValueError, match="variant='weak'.*valid"):
        d.run_study([("10cm-6cm-25%", "h1.0"), ("10cm-6cm-25%", "weak")], progress=False)
    with pytest.raises(ValueError, match="family='10cm-6cm-99%'.*valid"):
        d.run_study([("10cm-6cm-99%", "h1.0")], progress=False)
    assert ran == []


def test_a_family_without_a_frozen_threshold_is_refused(monkeypatch):
    monkeypatch.setattr(d, "family_bracket", lambda f, v: Bracket(None, 12.0))
    with pytest.raises(ValueError, match="no two-sided threshold"):
        d.bisect_variant("10cm-6cm-15%", "h1.0")


def test_the_bisection_is_seeded_at_the_frozen_threshold(monkeypatch):
    seen = {}
    monkeypatch.setattr(d, "family_bracket", lambda f, v: Bracket(16.5, 17.5))
    import porosph.replication.runs as runs
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: seen.update(k) or {})
    d.bisect_variant("10cm-6cm-25%", "av_support")
    assert seen["bracket"] == Bracket(16.5, 17.5)
    assert seen["settings"] == {"av_length": 2.0}
    assert seen["physics_version"] == d.BASE_VERSION
    assert str(seen["root"]).endswith("study/dissipation/av_support")


def test_energy_split_means_the_fractions_of_the_bracketing_runs():
    rec = lambda av: dict(status="ok", E_init=2.0, energy=dict(
        artificial_viscosity=av, plastic=2.0 - av, elastic=0.0, kinetic_cm_frame=0.0))
    e = d.energy_split([rec(1.0), rec(1.6), None])
    assert e["viscous"] == pytest.approx(0.65) and e["plastic"] == pytest.approx(0.35)
    assert d.energy_split([None]) is None


def test_systematic_range_spans_the_bisected_settings_and_places_the_paper(monkeypatch):
    row = lambda fam, var, v: dict(family=fam, variant=var, v_th=v, err=0.5)
    monkeypatch.setattr(d, "table", lambda variants=(), tier=d.TIER: [
        row("10cm-6cm-25%", "frozen (v5)", 18.0), row("10cm-6cm-25%", "h1.0", 16.0),
        row("10cm-6cm-25%", "heun", None), row("10cm-6cm-15%", "frozen (v5)", 7.5)])
    got = {r["family"]: r for r in d.systematic_range()}
    assert set(got) == {"10cm-6cm-25%", "10cm-6cm-15%"}
    r = got["10cm-6cm-25%"]
    assert (r["low"], r["low_setting"], r["high"], r["high_setting"], r["settings"]) == (
        16.0, "h1.0", 18.0, "frozen (v5)", 2)
    assert r["paper_inside"] is False  # the paper's 10.5 +- 0.5
    assert got["10cm-6cm-15%"]["paper_inside"] is True  # 7.5 +- 0.5 meets 6.75 +- 0.75
    # at the re-measure tier a family needs the frozen setting and a variant to span
    finer = {r["family"]: r for r in d.systematic_range(tier=d.FINER_TIER)}
    assert set(finer) == {"10cm-6cm-25%"} and finer["10cm-6cm-25%"]["tier"] == d.FINER_TIER


def test_drop_scenes_of_the_frozen_setting_go_to_the_tier_records(monkeypatch):
    import porosph.replication.runs as runs
    calls = []
    monkeypatch.setattr(d, "records", lambda variant: {})
    monkeypatch.setattr(runs, "run_scenario", lambda sc, tier, root, threads, **k:
                        calls.append((sc, tier, root, k["settings"])) or {})
    d.run_drop_scenes(None)
    d.run_drop_scenes("balsara")
    assert [c[0] for c in calls] == 2 * list(d.DROP_SCENES)
    assert {c[1] for c in calls} == {d.TIER}
    assert [c[2] for c in calls[:3]] == [None] * 3 and [c[3] for c in calls[:3]] == [None] * 3
    assert str(calls[3][2]).endswith("study/dissipation/balsara")
    assert calls[3][3] == {"balsara": True}
    with pytest.raises(ValueError, match="variant='weak'"):
        d.run_drop_scenes("weak")


def test_finer_seeds_scale_the_frozen_threshold_and_a_variants(monkeypatch):
    import porosph.replication.timestep as ts
    br = {(None, "x3"): Bracket(17.5, 18.5), (None, "q2"): Bracket(14.0, 15.0),
          ("h1.0", "x3"): Bracket(15.5, 16.5), ("h1.0", "q2"): Bracket(None, 13.0)}
    monkeypatch.setattr(d, "family_bracket", lambda f, v, tier=d.TIER: br[(v, tier)])
    monkeypatch.setattr(ts, "version_records", lambda tier, v: tier)
    monkeypatch.setattr(d, "lattice_bracket", lambda recs, config: {
        "x2": Bracket(15.0, 15.5), "x3": Bracket(16.25, 16.75)}[recs])
    # the frozen one's own q2 bracket is two-sided: it is the seed
    assert d.finer_seed("10cm-6cm-25%", None) == Bracket(14.0, 15.0)
    # a variant: frozen q2 (14.5) x its x3 ratio (16.0 / 18.0)
    assert d.finer_seed("10cm-6cm-25%", "h1.0") == Bracket(12.39, 13.39)
    br[(None, "q2")] = Bracket(None, None)
    # no q2 runs: 18.0 x v3's 15.25 / 16.5
    assert d.finer_seed("10cm-6cm-25%", None) == Bracket(16.14, 17.14)
    with pytest.raises(ValueError, match="needs two-sided thresholds"):
        d.finer_seed("10cm-6cm-25%", "h1.0")


def test_finer_refuses_unknown_variants_before_any_run(monkeypatch):
    import porosph.replication.runs as runs
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(ValueError, match="variant='weak'"):
        d.bisect_finer("10cm-6cm-25%", "weak")
    with pytest.raises(ValueError, match="family='10cm-6cm-45%'"):
        d.bisect_finer("10cm-6cm-45%", "heun")


def test_finer_jobs_follow_the_variants_that_move_a_family(monkeypatch):
    row = lambda fam, var, dv: dict(family=fam, variant=var, dv_th=dv)
    monkeypatch.setattr(d, "table", lambda *a, **k: [
        row("10cm-6cm-25%", "frozen (v5)", 0.0), row("10cm-6cm-25%", "h1.0", -2.0),
        row("10cm-6cm-25%", "balsara", -1.5), row("10cm-6cm-15%", "av_support", 1.0),
        row("10cm-6cm-15%", "h1.5", None)])
    q = lambda fam: (d.FINER_TIER, fam)
    assert d.finer_jobs() == [(q("10cm-6cm-25%"), None), (q("10cm-6cm-25%"), "h1.0"),
                              (q("10cm-6cm-25%"), "balsara")]
    ran = []
    monkeypatch.setattr(d, "_job", lambda job: ran.append(job))
    with pytest.raises(ValueError, match="variant='weak'"):
        d.run_study([(q("10cm-6cm-25%"), None), (q("10cm-6cm-25%"), "weak")], progress=False)
    assert ran == []


def test_a_frozen_threshold_already_bisected_at_5mm_is_not_run_again(monkeypatch):
    import porosph.replication.runs as runs
    monkeypatch.setattr(d, "family_bracket", lambda f, v, tier=d.TIER: Bracket(13.9, 14.4))
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: pytest.fail("ran"))
    got = d.bisect_finer("10cm-6cm-35%", None)
    assert (got["v_th"], got["err"], got["converged"]) == (14.15, 0.25, True)


def test_a_seed_one_bisection_wide_is_still_bisected(monkeypatch):
    """Only the family's own 5.2 mm runs count as bisected; a seed is where runs start."""
    import porosph.replication.runs as runs
    seen = {}
    monkeypatch.setattr(d, "family_bracket", lambda f, v, tier=d.TIER: Bracket(None, None))
    monkeypatch.setattr(d, "finer_seed", lambda f, v, tol: Bracket(16.09, 17.09))
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: seen.update(k) or {})
    d.bisect_finer("10cm-6cm-25%", None)
    assert seen["bracket"] == Bracket(16.09, 17.09) and seen["root"] is None
    assert seen["settings"] is None


def test_reference_fall_is_from_the_study_tier_to_the_finest_bisected(monkeypatch):
    import porosph.replication.timestep as ts
    row = lambda tier, mm, v, vth, g="3d": dict(tier=tier, spacing_mm=mm, physics_version=v,
                                                 v_th=vth, geometry=g)
    monkeypatch.setattr(ts, "reference_ladder", lambda: [
        row("x3", 7.8, 5, 20.87), row("x3", 7.8, 3, 16.87), row("q1.5", 3.9, 5, None, "quarter"),
        row("q1", 2.6, 5, 10.75, "quarter"), row("q1", 2.6, 3, 9.0, "quarter")])
    f = d.reference_fall()
    assert (f["coarse"], f["fine"], f["fine_mm"], f["fall"]) == (20.87, 10.75, 2.6, 10.12)
    monkeypatch.setattr(ts, "reference_ladder", lambda: [row("q1", 2.6, 5, 10.75)])
    assert d.reference_fall() is None


def test_a_variants_checkpoint_is_kept_as_an_unfinished_record_of_that_variant(
        tmp_path, monkeypatch):
    import numpy as np

    import porosph.replication.runs as runs
    from porosph.replication.records import record_path, unfinished_root
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    sc = Scenario(0.35, 0.10, 0.06, 25.37)
    ck = record_path(sc, d.TIER, d.variant_root("h1.5"), d.BASE_VERSION).with_suffix(
        ".ckpt.npz")
    ck.parent.mkdir(parents=True)
    np.savez(ck, x=np.zeros(1))
    # a checkpoint of a configuration outside the study is not the study's
    np.savez(ck.with_name("8cm-6cm-35pc-12ms_d7.8mm.ckpt.npz"), x=np.zeros(1))
    assert d.pending_checkpoints() == [("h1.5", d.TIER, sc)]
    kept = []
    monkeypatch.setattr(runs, "keep_unfinished", lambda sc, tier, **k: kept.append(
        (sc, tier, k)) or {})
    d.keep_unfinished_runs()
    (sc_, tier, k), = kept
    assert (sc_, tier, k["root"], k["physics_version"]) == (
        sc, d.TIER, d.variant_root("h1.5"), d.BASE_VERSION)
    assert k["out_root"] == unfinished_root() / "dissipation" / "h1.5"


def test_the_smoothing_length_series_puts_each_threshold_at_its_h(monkeypatch):
    br = {("x3", None): Bracket(17.5, 18.5), ("q2", None): Bracket(14.0, 15.0),
          ("x3", "h1.0"): Bracket(15.5, 16.5), ("q2", "h1.5"): Bracket(15.0, 16.0)}
    monkeypatch.setattr(d, "family_bracket",
                        lambda f, v, tier=d.TIER: br.get((tier, v), Bracket(None, 12.0))
                        if f == "10cm-6cm-35%" else Bracket(None, None))
    rows = d.smoothing_length_series()
    got = {(r["tier"], r["h_factor"]): (r["h_mm"], r["v_th"]) for r in rows}
    assert got == {("x3", 1.2): (9.36, 18.0), ("q2", 1.2): (6.24, 14.5),
                   ("x3", 1.0): (7.8, 16.0), ("q2", 1.5): (7.8, 15.5)}
    # 7.8 mm at h = 1.0 spacing and 5.2 mm at 1.5 spacings share h = 7.8 mm
    assert d.same_h_pairs(rows) == [dict(family="10cm-6cm-35%", h_mm=7.8, fine="q2",
                                         coarse="x3", dv_th=-0.5, err=1.0)]


def test_a_variants_unfinished_record_goes_once_its_run_is_decided(tmp_path, monkeypatch):
    from dataclasses import asdict

    from porosph import io
    from porosph.replication.records import record_path, unfinished_root
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    done, open_ = (Scenario(0.25, 0.10, 0.06, v) for v in (15.25, 16.75))
    unf = unfinished_root() / "dissipation" / "av_support"
    for sc in (done, open_):
        io.write_json_atomic(record_path(sc, d.FINER_TIER, unf, d.BASE_VERSION),
                             dict(status="unfinished", t_stop=0.1, scenario=asdict(sc)))
    io.write_json_atomic(record_path(done, d.FINER_TIER, d.variant_root("av_support"),
                                     d.BASE_VERSION),
                         dict(status="ok", growth=True, m1=2.55, m_t=2.10, m_p=0.47,
                              E_init=1.0, E_diss=0.5, scenario=asdict(done)))
    # the frozen setting's decided run of the same scenario is not the variant's
    io.write_json_atomic(record_path(open_, d.FINER_TIER, None, d.BASE_VERSION),
                         dict(status="ok", growth=False, m1=1.0, m_t=2.10, m_p=0.47,
                              E_init=1.0, E_diss=0.5, scenario=asdict(open_)))
    assert d.remove_superseded() == [record_path(done, d.FINER_TIER, unf, d.BASE_VERSION)]
    assert [p.name for p in sorted((unf / d.FINER_TIER / f"p{d.BASE_VERSION}").iterdir())
            ] == [record_path(open_, d.FINER_TIER, unf, d.BASE_VERSION).name]
