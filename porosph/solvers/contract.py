"""The one contract of porosph's three solvers, and the one place a scene's geometry picks
its solver.

Every solver -- :class:`~porosph.sph.integrator.Integrator` (3-D), :class:`~porosph.solvers.symmetry.
MirrorIntegrator` (the quarter of a mirror-symmetric scene) and :class:`~porosph.solvers.axisym.
AxisymIntegrator` (rings in the (r, z) half-plane) -- offers what :class:`Solver` lists, so
run control (porosph.run.simulation) and the outcome analysis never ask which one they hold.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

from ..sph.integrator import Integrator, NumericalSettings
from ..material import MaterialVariant


class Solver(Protocol):
    """What run control reads and calls (attributes, then methods)."""

    t: float            #: simulated time [s]
    steps: int          #: steps taken
    dt: float           #: the last step [s]
    dt_limit: tuple     #: (what set the last dt, index of the limiting particle or -1)
    h: float            #: smoothing length [m]
    rho_s: float        #: matrix density [kg/m^3] (filling factor = rho / rho_s)
    regime: np.ndarray  #: per particle: 0 elastic, 1 compressive, 2 tensile yield surface
    rings: bool         #: particles are axisymmetric rings (masses and sums per ring)
    device: str         #: where the pair loop runs: 'cpu' or 'gpu'
    checkpointable: bool  #: checkpoint_state / restore_state hold everything a step reads

    def step(self, dt: float | None = None) -> float:
        """Advance one step (dt from the solver's limits unless given); returns dt."""

    def state(self):
        """(particles, pressures) of the whole body (mirror images included)."""

    def energy_budget(self, P) -> dict:
        """Energy split of a whole-body state (porosph.sph.diagnostics.energy_budget)."""

    def momentum(self, P):
        """(linear, angular) momentum of a whole-body state."""

    def analyse(self, P, m_t: float, m_p: float, e_init: float, link: float):
        """Outcome record and fragment ranks of a whole-body state."""

    def bulk_kinetic_energy(self, ranked, P, link: float) -> float:
        """Kinetic energy of the fragments' motion apart (porosph.sph.diagnostics)."""

    def require_checkpointable(self) -> None:
        """Raise ValueError naming the solver if it cannot be checkpointed."""

    def checkpoint_state(self) -> dict:
        """Everything the next step reads, as plain arrays."""

    def restore_state(self, d) -> None:
        """Continue from :meth:`checkpoint_state` bit for bit."""


#: where a solver's pair loop can run
DEVICES = ("cpu", "gpu")


def check_device(device: str) -> str:
    """Refuse an unknown device name (one line naming the valid ones)."""
    if device not in DEVICES:
        raise ValueError(f"device={device!r} is unknown; valid: {list(DEVICES)}")
    return device


def solver_class(geometry: str, device: str = "cpu") -> type:
    """The solver of a geometry ('3d', 'quarter', 'axisym') on a device ('cpu', or 'gpu' for
    the 3-D solver: porosph.solvers.gpu)."""
    if check_device(device) == "gpu":
        if geometry != "3d":
            raise ValueError(f"device='gpu' runs 3-D scenes only, not geometry={geometry!r}")
        from .gpu import GpuIntegrator
        return GpuIntegrator
    if geometry == "axisym":
        from .axisym import AxisymIntegrator
        return AxisymIntegrator
    if geometry == "quarter":
        from .symmetry import MirrorIntegrator
        return MirrorIntegrator
    if geometry == "3d":
        return Integrator
    raise ValueError(f"geometry={geometry!r} is unknown; valid: '3d', 'quarter', 'axisym'")


def solver_for(scene, settings: NumericalSettings, material: MaterialVariant | None,
               device: str = "cpu") -> Solver:
    """The solver of a scene on ``device``, set up on its particles."""
    return solver_class(scene.geometry, device)(scene.particles, scene.spacing, settings,
                                                material=material)
