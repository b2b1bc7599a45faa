"""The published tables as data: internally consistent and matching the paper's text."""
import csv
import json
from collections import defaultdict
from pathlib import Path

import pytest

D = Path(__file__).resolve().parents[1] / "porosph" / "published"


def _runs():
    with open(D / "runs.csv") as f:
        return list(csv.DictReader(f))


def test_counts_and_tables():
    rows = _runs()
    assert len(rows) == 163
    assert len({(r["phi"], r["R_t_cm"], r["R_p_cm"], r["v_ms"]) for r in rows}) == 138
    assert {r["table"] for r in rows} == {"projectile_size", "target_size", "constant_ratio",
                                         "porosity"}


def test_repeated_rows_agree_and_configurations_are_monotonic():
    outcome = {}
    conf = defaultdict(lambda: {"Yes": [], "No": []})
    for r in _runs():
        key = (float(r["phi"]), float(r["R_t_cm"]), float(r["R_p_cm"]), float(r["v_ms"]))
        assert outcome.setdefault(key, r["growth"]) == r["growth"]
        conf[key[:3]][r["growth"]].append(key[3])
    for k, c in conf.items():
        if c["Yes"] and c["No"]:
            assert max(c["Yes"]) < min(c["No"]), k


def test_reference_bracket_and_fits():
    ref = json.loads((D / "reference.json").read_text())
    rows = [r for r in _runs() if r["reference"] == "True" and r["table"] == "porosity"]
    v = {r["growth"]: float(r["v_ms"]) for r in rows}
    assert (v["Yes"] + v["No"]) / 2 == ref["v_th_ms"]
    assert (v["No"] - v["Yes"]) / 2 == ref["v_th_err_ms"]
    with open(D / "fits.csv") as f:
        fit = {float(r["phi"]): r for r in csv.DictReader(f)}
    f35 = fit[0.35]
    assert float(f35["eta_r"]) * 6 ** float(f35["sigma_r"]) == pytest.approx(12.25, rel=0.05)
    assert float(f35["eta_m"]) * 630 ** float(f35["sigma_m"]) == pytest.approx(12.25, rel=0.05)
