"""porosph: SPH collisions of porous SiO2 dust aggregates (Meru et al. 2013 replication)."""
__version__ = "0.1.0"

from .material import (bulk_modulus, compressive_strength, shear_strength,  # noqa: E402,F401
                       tensile_strength)
from .sph.integrator import Integrator, NumericalSettings  # noqa: E402,F401
from .scenes import collision, lattice_sphere  # noqa: E402,F401
from .run.simulation import run_collision  # noqa: E402,F401
