"""Result records: where they live (the only owner of data paths), reading them safely, and the
queries on one tier's records."""
from __future__ import annotations

from pathlib import Path
import math
import os

from .. import checks
from .. import io
from .tiers import tier_name, tier_spacing, tier_version
from .published import Bracket, Scenario, bracket_of


def data_root() -> Path:
    """Where records, baselines and studies live: $POROSPH_DATA if set, else the checkout's
    ``data/`` when the package runs from one, else ``./data``."""
    env = os.environ.get("POROSPH_DATA")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "pyproject.toml").exists() and (checkout / "data").is_dir():
        return checkout / "data"
    return Path.cwd() / "data"


def results_root() -> Path:
    """Records of the pipeline's runs (data/results), resolved at each call so that
    $POROSPH_DATA set after import (a test's tmp directory) is honoured."""
    return data_root() / "results"


def unfinished_root() -> Path:
    """Records of checkpointed runs stopped before a decision (data/study/unfinished)."""
    return study_root("unfinished")


def study_root(name: str) -> Path:
    """Records root of a numerical or hypothesis study (data/study/<name>)."""
    return data_root() / "study" / name


def baselines_root() -> Path:
    """The CI check's measured baselines (data/baselines)."""
    return data_root() / "baselines"


def snapshots_root() -> Path:
    """HDF5 snapshots for renders (data/snapshots)."""
    return data_root() / "snapshots"


# ------------------------------------------------------------------------- records ---
def record_dir(tier: str, root: Path | str | None = None,
               physics_version: int | None = None) -> Path:
    """Records of a tier for one physics version (default: the code's) under ``root``
    (default data/results)."""
    version = tier_version(tier, physics_version)
    return (Path(root) if root else results_root()) / tier_name(tier) / f"p{version}"


def record_path(sc: Scenario, tier: str, root: Path | None = None,
                physics_version: int | None = None) -> Path:
    return record_dir(tier, root, physics_version) / (sc.stem(tier_spacing(tier)) + ".json")


def pending_scenarios(tier: str, configs, root: Path | None = None,
                      physics_version: int | None = None) -> list[Scenario]:
    """The ``tier`` scenarios of ``configs`` with a checkpoint (<record>.ckpt.npz) under
    ``root``: runs started and not decided (a run removes its checkpoint when it ends)."""
    import re
    from .tiers import tier_scenario
    out = []
    for ck in sorted(record_dir(tier, root, physics_version).glob("*.ckpt.npz")):
        name = ck.name[:-len(".ckpt.npz")]
        m = re.search(r"-([0-9.]+)ms_", name)
        for c in configs if m else ():
            sc = tier_scenario(Scenario(*c, float(m.group(1))), tier)
            if record_path(sc, tier, root, physics_version).name == name + ".json":
                out.append(sc)
    return out


def record_problem(rec) -> str | None:
    """Why a parsed record cannot be used as a result (None: it can).  A record is an
    object with a valid ``scenario``; status 'ok' also needs the outcome fields."""
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not an object"
    s = rec.get("scenario")
    if not isinstance(s, dict):
        return "no 'scenario' object"
    try:
        sc = Scenario(**s)
        for k in ("phi", "R_t", "R_p", "v"):
            checks.positive(f"scenario.{k}", getattr(sc, k))
    except (TypeError, ValueError) as e:
        return f"invalid scenario ({e})"
    status = rec.get("status")
    if not isinstance(status, str):
        return "no 'status'"
    if status == "ok":
        if not isinstance(rec.get("growth"), bool):
            return "status 'ok' without a growth outcome (true/false)"
        for k in ("m1", "m_t", "m_p", "E_init", "E_diss"):
            x = rec.get(k)
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                return f"status 'ok' without a finite number '{k}' (got {x!r})"
        for k in ("m_t", "m_p", "E_init"):
            if rec[k] <= 0:
                return f"'{k}' = {rec[k]!r} is not positive"
        if rec["m1"] < 0:
            return f"'m1' = {rec['m1']!r} is negative"
        from ..sph.diagnostics import grew
        if rec["growth"] != grew(rec["m1"], rec["m_t"]):
            return (f"'growth' = {rec['growth']} contradicts m1 = {rec['m1']!r} against "
                    f"m_t = {rec['m_t']!r} (growth means m1 > m_t beyond round-off)")
    return None


def record_name_problem(path: Path, rec: dict, tier: str) -> str | None:
    """Why a usable record cannot stand under its file name (None: it can): it must hold
    the scenario its name says, at the tier's spacing."""
    stem = Scenario(**rec["scenario"]).stem(tier_spacing(tier))
    if stem != Path(path).stem:
        return f"it holds the scenario of {stem}.json, not of its own name"
    return None


def record_lock(path: Path) -> Path:
    """The lock a run holds on its record while it simulates and writes it."""
    return path.with_name(f".{path.stem}.lock")


def load_records(tier: str, root: Path | None = None,
                 physics_version: int | None = None, damaged: list | None = None) -> dict:
    """Finished records of a tier by Scenario (failed runs included, flagged); an older
    ``physics_version`` reads the records kept from before a physics change.

    Hidden files (temporaries, locks) are never read.  A record that cannot be read or
    used (truncated, not an object, no scenario, 'ok' without an outcome) is never taken
    for a result: it is left out with a warning naming it, and appended to ``damaged``
    as (path, reason) when a list is given (a sweep then runs that scenario again)."""
    import warnings
    out = {}
    d = record_dir(tier, root, physics_version)
    if not d.exists():
        return out
    for p in sorted(d.glob("*.json")):
        if p.name.startswith("."):
            continue
        try:
            rec = io.read_json_object(p, "record")
            why = record_problem(rec)
        except io.DamagedFile as e:
            why = str(e)
        if why is None:
            why = record_name_problem(p, rec, tier)
        if why is not None:
            msg = why if why.startswith("record ") else f"record {p} is damaged: {why}"
            warnings.warn(msg + "; ignored", RuntimeWarning, stacklevel=2)
            if damaged is not None:
                damaged.append((p, why))
            continue
        out[Scenario(**rec["scenario"])] = rec
    return out


def unfinished_records(tier: str, physics_version: int | None = None,
                       root: Path | None = None, decided_root: Path | None = None) -> dict:
    """Records of runs stopped undecided (runs.keep_unfinished; under ``root``, default
    data/study/unfinished) whose scenario has no decided record yet among the tier's
    records under ``decided_root`` (default data/results): once the run is resumed and
    decided, its older undecided state is no longer shown as a result."""
    decided = _decided(tier, decided_root, physics_version)
    return {s: r for s, r in load_records(tier, root or unfinished_root(),
                                          physics_version).items() if s not in decided}


def _decided(tier: str, root: Path | None, physics_version: int | None) -> set:
    """The scenarios with an 'ok' record (a failed run decides nothing)."""
    return {s for s, r in load_records(tier, root, physics_version).items()
            if r.get("status") == "ok"}


def remove_superseded_unfinished(tier: str, physics_version: int | None = None,
                                 root: Path | None = None,
                                 decided_root: Path | None = None) -> list[Path]:
    """Delete the unfinished records (under ``root``, as in :func:`unfinished_records`)
    whose run has since been resumed and decided under ``decided_root``; the deleted
    paths.  A failed record decides nothing, so its undecided state stays."""
    version, root = tier_version(tier, physics_version), root or unfinished_root()
    decided = _decided(tier, decided_root, version)
    gone = [record_path(s, tier, root, version)
            for s in load_records(tier, root, version) if s in decided]
    for path in gone:
        path.unlink()
    return gone


def lattice_records(recs: dict, config, lattice: str = "cubic", anchor: str = "corner",
                    jitter: float = 0.0, rotate_target: float = 0.0,
                    rotate_projectile: float = 0.0) -> dict:
    """The finished records of a configuration on one lattice (unrotated by default)."""
    return {s: r for s, r in recs.items()
            if s.config == config and r.get("status") == "ok"
            and s.lattice == lattice and s.anchor == anchor and s.jitter == jitter
            and s.rotate_target == rotate_target and s.rotate_projectile == rotate_projectile}


def lattice_bracket(recs: dict, config, lattice: str = "cubic", anchor: str = "corner",
                    jitter: float = 0.0, rotate_target: float = 0.0,
                    rotate_projectile: float = 0.0) -> Bracket:
    """Our bracket of a configuration from the records of one lattice."""
    return bracket_of([(s.v, bool(r["growth"])) for s, r in
                       lattice_records(recs, config, lattice, anchor, jitter, rotate_target,
                                       rotate_projectile).items()])


def near_threshold(recs: dict, config, anchor: str = "corner") -> dict:
    """Our runs of a configuration closest to its threshold: the fastest growth run and the
    slowest fragmentation run (cubic, unrotated, no jitter, anchored at ``anchor``: the
    paper's corner by default; None where a side is missing)."""
    runs = sorted(((s.v, r) for s, r in lattice_records(recs, tuple(config),
                                                        anchor=anchor).items()),
                  key=lambda t: t[0])
    grow = [r for v, r in runs if r["growth"]]
    frag = [r for v, r in runs if not r["growth"]]
    return dict(growth=grow[-1] if grow else None, fragmentation=frag[0] if frag else None)


def record_row(rec: dict) -> dict:
    """The quantities a figure reads from one result record (flat dict)."""
    sc = rec["scenario"]
    from ..sph.diagnostics import e_diss_max
    return dict(name=rec["name"], phi=sc["phi"], R_t_cm=sc["R_t"] * 100,
                R_p_cm=sc["R_p"] * 100, v=sc["v"], growth=bool(rec["growth"]),
                neutral=bool(rec.get("neutral")), m1_over_mt=rec["m1"] / rec["m_t"],
                E_diss=rec["E_diss"], E_init=rec["E_init"],
                E_diss_percent=100.0 * rec["E_diss"] / float(e_diss_max(rec["m_t"],
                                                                       rec["m_p"], sc["v"])),
                phi_largest=rec["phi_largest"], wall_s=rec["wall_s"],
                t_stop=rec["t_stop"], stop_reason=rec["stop_reason"])


def snapshot_path(sc: Scenario, tier: str, root: Path | None = None,
                  physics_version: int | None = None) -> Path:
    """Where the render snapshots of a scenario at a tier (and physics version) live."""
    base = Path(root) if root else snapshots_root()
    return base / tier_name(tier) / f"p{tier_version(tier, physics_version)}" / (
        sc.stem(tier_spacing(tier)) + ".h5")
