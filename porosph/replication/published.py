"""The paper's tables as scenarios: table rows, bracketing pairs and the published thresholds."""
from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict
from dataclasses import dataclass
from pathlib import Path
import csv

from ..run.naming import record_stem, scenario_name


#: The paper's tables ship inside the package (found from an installed package too).
PUBLISHED = Path(__file__).resolve().parents[1] / "published"


@dataclass(frozen=True)
class Scenario:
    """One collision of the paper's tables (SI units)."""

    phi: float
    R_t: float
    R_p: float
    v: float
    lattice: str = "cubic"
    anchor: str = "corner"
    rotate_target: float = 0.0
    rotate_projectile: float = 0.0
    jitter: float = 0.0

    def __post_init__(self):
        from ..scenes import validate_bodies, validate_lattice
        if self.v is None:
            raise ValueError("v=None: a scenario needs its collision speed (m/s)")
        validate_bodies(self.R_t, self.R_p, self.phi, self.v)
        validate_lattice(self.lattice, self.anchor, self.rotate_target,
                         self.rotate_projectile, self.jitter)

    @property
    def config(self):
        return (self.phi, self.R_t, self.R_p)

    @property
    def name(self) -> str:
        return scenario_name(asdict(self))

    def stem(self, spacing: float) -> str:
        return record_stem(dict(asdict(self), spacing=spacing))


def _f(x):
    return float(x)


def published_runs(path: Path | None = None) -> list[dict]:
    """Rows of runs.csv with typed values and a Scenario each."""
    with open(path or PUBLISHED / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        sc = Scenario(round(_f(r["phi"]), 6), _f(r["R_t_cm"]) / 100, _f(r["R_p_cm"]) / 100,
                      _f(r["v_ms"]))
        out.append(dict(r, scenario=sc, growth=r["growth"] == "Yes",
                        neutral=r["neutral"] == "True",
                        four_population=r["four_population"] == "True"))
    return out


def bracketing_scenarios(rows=None) -> list[Scenario]:
    """The published bracketing pair (highest growth, lowest fragmentation speed) of every
    configuration that has both, plus the single row of one-sided configurations."""
    rows = rows or published_runs()
    out = []
    for c, b in published_brackets(rows).items():
        for v in (b.v_grow, b.v_frag):
            if v is not None:
                out.append(Scenario(c[0], c[1], c[2], v))
    return list(dict.fromkeys(out))


#: the lowest filling factor of the rows that decide the drop (Sect. 6: growth is lost above
#: phi ~ 37 %)
DROP_PHI = 0.39


def drop_scenarios(rows=None) -> list[Scenario]:
    """The rows at phi >= DROP_PHI that do not grow in the paper (the drop claim's 18)."""
    rows = rows or published_runs()
    return distinct_scenarios([r for r in rows
                               if r["scenario"].phi >= DROP_PHI and not r["growth"]])


def select(subset: str = "all") -> list[Scenario]:
    """Scenarios of a named subset: 'all' (138 distinct runs), 'brackets' (bracketing pairs),
    'drop' (:func:`drop_scenarios`) or a table name (projectile_size, target_size,
    constant_ratio, porosity)."""
    rows = published_runs()
    if subset == "all":
        return distinct_scenarios(rows)
    if subset == "brackets":
        return bracketing_scenarios(rows)
    if subset == "drop":
        return drop_scenarios(rows)
    tables = {r["table"] for r in rows}
    if subset in tables:
        return distinct_scenarios([r for r in rows if r["table"] == subset])
    raise ValueError(f"subset={subset!r} is unknown; valid: all, brackets, drop, "
                     f"{sorted(tables)}")


def distinct_scenarios(rows=None) -> list[Scenario]:
    seen = {}
    for r in rows or published_runs():
        seen.setdefault(r["scenario"], None)
    return list(seen)


@dataclass
class Bracket:
    """Highest growth and lowest fragmentation speed of a configuration."""

    v_grow: float | None
    v_frag: float | None

    @property
    def v_th(self):
        """Midpoint (paper's definition); a one-sided bracket gives None."""
        if self.v_grow is None or self.v_frag is None:
            return None
        return 0.5 * (self.v_grow + self.v_frag)

    @property
    def err(self):
        if self.v_th is None:
            return None
        return 0.5 * (self.v_frag - self.v_grow)

    @property
    def kind(self) -> str:
        if self.v_grow is not None and self.v_frag is not None:
            return "bracket" if self.v_grow < self.v_frag else "inverted"
        if self.v_grow is None and self.v_frag is None:
            return "none"  # no runs: neither limit is known
        return "lower_limit" if self.v_grow is not None else "upper_limit"

    def describe(self) -> str:
        """'v_th +- err', '> v', '< v' or 'no runs', to two decimals (m/s)."""
        def g(x):
            return f"{round(x, 2):g}"
        if self.kind == "none":
            return "no runs"
        if self.kind == "lower_limit":
            return f"> {g(self.v_grow)}"
        if self.kind == "upper_limit":
            return f"< {g(self.v_frag)}"
        if self.kind == "inverted":  # fragments below a speed that grows: no threshold
            return f"inverted (grows at {g(self.v_grow)}, fragments at {g(self.v_frag)})"
        return f"{g(self.v_th)} +- {g(self.err)}"


def bracket_of(outcomes) -> Bracket:
    """Bracket from (v, growth) pairs."""
    g = [v for v, grow in outcomes if grow]
    f = [v for v, grow in outcomes if not grow]
    return Bracket(max(g) if g else None, min(f) if f else None)


def published_brackets(rows=None) -> dict:
    by = defaultdict(set)
    for r in rows or published_runs():
        by[r["scenario"].config].add((r["scenario"].v, r["growth"]))
    return {c: bracket_of(o) for c, o in by.items()}


def appendix_runs() -> list[dict]:
    """The paper's appendix (lattice type and rotation) as rows: the CSV fields plus
    ``scenario`` (a Scenario with its lattice and rotations) and ``growth`` (bool)."""
    with open(PUBLISHED / "appendix.csv") as f:
        rows = list(csv.DictReader(f))
    return [dict(a, growth=a["growth"] == "Yes",
                 scenario=Scenario(float(a["phi"]), float(a["R_t_cm"]) / 100,
                                   float(a["R_p_cm"]) / 100, float(a["v_ms"]),
                                   lattice=a["lattice"],
                                   rotate_target=float(a["rotate_target_deg"]),
                                   rotate_projectile=float(a["rotate_projectile_deg"])))
            for a in rows]
