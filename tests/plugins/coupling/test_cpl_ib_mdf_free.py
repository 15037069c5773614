"""ib: multi-direct forcing with a free particle lighter than 10 rho_f.

Measured (plugins/coupling/ib/component.py, MDF_FREE_WARN; docs/coupling.md): the
single-settling disk (rho_p / rho_f = 2, 4 cells per radius, BGK, tau 1) with
``iterations: 3`` diverges within a few hundred steps; the same disk with
``iterations: 1`` settles. The set-up warns, and the divergence guard names the
cause with its fix instead of a generic one.
"""
import warnings

import pytest

import lbdem
import lbdem.accuracy as A
from lbdem.errors import DivergenceError
from lbdem.plugins.coupling.ib.component import MDF_FREE_WARN


def _sim(iterations, *extra):
    sc = A.settling_scene(4, "ib", [f"coupling.iterations={iterations}",
                                    "fluid.collision=bgk", *extra], A.STOKES_SETTLING)
    return lbdem.Simulation(sc)          # set-up (and its warnings) here


def test_setup_warns_and_guard_names_multi_direct_forcing():
    with pytest.warns(UserWarning, match="multi-direct forcing"):
        sim = _sim(3)
    with pytest.raises(DivergenceError, match="multi-direct forcing") as err:
        sim.run(2000)
    assert "coupling.iterations: 1" in str(err.value)
    assert sim.step_count < 2000


def test_single_forcing_and_heavy_particles_are_not_warned():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim = _sim(1)
        heavy = _sim(3, f"particles.0.density={1000.0 * MDF_FREE_WARN}")
        sim.run(300)        # the same disk with direct forcing settles
        heavy.run(1)
    assert A.coupling_of(sim).divergence_causes(sim) == []
    assert A.coupling_of(heavy).divergence_causes(heavy) == []
    assert sim.particles.vy[0] < 0
