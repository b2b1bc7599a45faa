"""Why a collision run stops: the named stop rules, and the rule that decides growth early."""
from __future__ import annotations

from dataclasses import dataclass

from ..sph import diagnostics as dg

#: every stop reason of a record, in the order run control tests them each step:
#: t_end reached, paused after stop_after_steps (checkpointed), interrupted by a signal
#: (checkpointed), a non-finite step or state, fragmented (m1 < m_t), decided as growth
#: (early stop), the wall limit of the call
STOP_REASONS = ("t_end", "paused", "interrupted", "nan", "fragmented", "decided", "wall_limit")

#: stop reasons that decide a run (an outcome); any other stop leaves it undecided
DECIDING_STOPS = ("t_end", "fragmented", "decided")


#: the kinetic energies a DecisionRule can read (its ``energy``)
ENERGIES = ("total", "internal")


@dataclass(frozen=True)
class DecisionRule:
    """When a run that has not fragmented is decided as growth (early termination).

    Growth is decided once, at every check during the last ``hold`` seconds, (1) the kinetic
    energy left in the centre-of-mass frame is below ``kinetic_fraction`` x E_init and (2)
    the largest body is heavier than the target even when bodies are linked only by
    nearest/face-diagonal neighbours (``tight_link`` x lattice spacing instead of the
    kernel support 2h = 2.4 spacings).

    Settled growth runs fall below 1e-5 E_init; a piece drifting off a target before it
    separates stays above (the performance chapter; validated on every full-length record
    by replication.validate_early_stop).

    ``energy``: which kinetic energy condition (1) reads.  "internal" (the rule in use):
    the motion inside the bodies only, E_kin_cm minus the bodies' bulk motion (history
    E_bulk), so separated ejecta, which never return, no longer count while a piece still
    linked to a body does.  "total": all of it in the centre-of-mass frame, so ejecta
    flying off a settled body keep a run undecided to the end (the rule of older records;
    each record keeps its rule as ``decision_rule``)."""

    kinetic_fraction: float = 1e-5
    tight_link: float = 1.5
    hold: float = 0.05
    energy: str = "internal"

    def __post_init__(self):
        for name, lo, hi in (("kinetic_fraction", 0.0, 1.0), ("tight_link", 0.5, 2.4),
                             ("hold", 0.0, 1.0)):
            v = getattr(self, name)
            if not (lo < v <= hi):
                raise ValueError(f"{name}={v!r} is outside ({lo}, {hi}]")
        if self.energy not in ENERGIES:
            raise ValueError(f"energy={self.energy!r} is not one of {ENERGIES}")

    def kinetic(self, history: dict, i: int):
        """The kinetic energy condition (1) reads at check ``i`` of a history; None where
        the history does not have it (E_bulk is recorded since the drift study)."""
        e = history["E_kin_cm"][i]
        if self.energy == "total":
            return e
        bulk = history.get("E_bulk") or []
        b = bulk[i] if -len(bulk) <= i < len(bulk) else None
        return None if b is None else e - b

    def reads(self, history: dict) -> bool:
        """Whether a history has what this rule reads at every check."""
        return all(self.kinetic(history, i) is not None for i in range(len(history["t"])))

    def quiet(self, e_kin_cm: float, e_init: float, m1_tight: float, m_t: float) -> bool:
        """Both conditions at one check."""
        return (e_kin_cm is not None and e_kin_cm < self.kinetic_fraction * e_init
                and dg.grew(m1_tight, m_t))

    def step(self, since, t: float, e_kin_cm: float, e_init: float, m1_tight: float,
             m_t: float):
        """One check: returns (start of the current quiet stretch or None, decided?)."""
        if self.quiet(e_kin_cm, e_init, m1_tight, m_t):
            since = t if since is None else since
        else:
            since = None
        return since, since is not None and t - since >= self.hold - 1e-9

    def decide(self, history: dict, e_init: float, m_t: float):
        """Index of the check at which this rule decides growth in a run's history (the
        same steps as run_collision), or None: lets a full-length record validate any
        rule after the fact."""
        since = None
        for i, t in enumerate(history["t"]):
            if dg.fragmented(history["m1"][i], m_t):
                return None  # fragmented first
            since, done = self.step(since, t, self.kinetic(history, i), e_init,
                                    history["m1_tight"][i], m_t)
            if done:
                return i
        return None
