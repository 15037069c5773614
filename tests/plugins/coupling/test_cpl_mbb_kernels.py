"""MBB kernels against the NumPy reference (plugins/coupling/mbb/reference.py).

The reference is the textbook push scheme in natural layout (close the links
of the previous geometry, cover / refill, collide, stream); the component
runs the AA kernels and overrides the processed nodes from gathered
populations. After several steps (both parities) populations, forces and
torques agree to round-off (1e-12) for every option, BGK and TRT, periodic
and walled domains, moving, rotating and fixed particles.
"""
import numpy as np
import pytest

import lbdem
from lbdem.plugins.coupling.mbb import kernels as K
from lbdem.plugins.coupling.mbb.reference import ReferenceMBB

from cpl_helpers import coupling_of, disk, natural, random_state, scene

NX, NY = 26, 22
WALLS = {"x": "periodic", "y": {"low": {"type": "wall", "velocity": [0.01, 0.0]},
                                "high": "wall"}}
FACES_WALLS = {"west": "periodic", "east": "periodic", "south": ("wall", 0.01, 0.0),
               "north": "wall"}
FACES_PERIODIC = {f: "periodic" for f in ("west", "east", "south", "north")}

PARTS = [disk(9.3, 9.7, 4.6, "prescribed", v=(0.08, -0.04), omega=0.004),
         disk(18.9, 12.2, 3.7, "fixed"),
         disk(22.6, 5.9, 3.1, "prescribed", v=(0.07, 0.05), omega=-0.003)]


def _compare(walls=False, tau=0.8, collision="bgk", g=(2e-5, -1e-5), steps=10, parts=PARTS, **cpl):
    sc = scene(NX, NY, tau=tau, collision=collision, force=g,
               boundaries=WALLS if walls else None, particles=parts,
               coupling={"type": "mbb", **cpl})
    sim = lbdem.Simulation(scene=sc)
    rho, ux, uy = random_state(sim)
    c = coupling_of(sim)
    P = {"x": [p["position"][0] for p in parts], "y": [p["position"][1] for p in parts],
         "r": [p["radius"] for p in parts], "u": [p["velocity"][0] for p in parts],
         "v": [p["velocity"][1] for p in parts], "w": [p["omega"] for p in parts]}
    for k, p in enumerate(parts):
        if p["motion"] == "fixed":
            P["u"][k] = P["v"][k] = P["w"][k] = 0.0
    ref = ReferenceMBB(NX, NY, FACES_WALLS if walls else FACES_PERIODIC, tau, collision, "guo",
                       particles=P, periodic=(True, not walls), force=g,
                       links=cpl.get("links", "halfway"),
                       refill=cpl.get("refill", "equilibrium"),
                       momentum_exchange=cpl.get("momentum_exchange", "galilean"))
    ref.initialise(rho, ux, uy)
    covered = refilled = 0
    for _ in range(steps):
        sim.step()
        ref.step()
        np.testing.assert_allclose(natural(sim), ref.populations(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(c.force, ref.force, rtol=1e-11, atol=1e-14)
        np.testing.assert_allclose(c.torque, ref.torque, rtol=1e-11, atol=1e-13)
        covered += int(np.sum(c.ntype[:c.nn] == K.T_COVERED))
        refilled += int(np.sum(c.ntype[:c.nn] == K.T_REFILL))
    assert covered > 0 and refilled > 0 and c.links > 0
    return sim, ref


@pytest.mark.parametrize("links", ["halfway", "bouzidi_linear", "bouzidi_quadratic"])
@pytest.mark.parametrize("collision", ["bgk", "trt"])
def test_links(links, collision):
    _compare(links=links, collision=collision)


@pytest.mark.parametrize("refill", ["equilibrium", "extrapolation"])
@pytest.mark.parametrize("mx", ["galilean", "standard"])
def test_refill_and_exchange(refill, mx):
    _compare(refill=refill, momentum_exchange=mx, walls=True, links="bouzidi_linear")


def test_link_fraction():
    # node at (-3, 0) from the centre, radius 2.5, link along +x: wall at 0.5 of the link
    assert K._link_fraction(-3.0, 0.0, 1.0, 0.0, 2.5) == pytest.approx(0.5)
    d = K._link_fraction(-2.0, -2.0, 1.0, 1.0, 2.0)
    assert np.hypot(-2 + d, -2 + d) == pytest.approx(2.0)


def test_mark_solid_matches_reference():
    X, Y, R = np.array([3.2, 20.1]), np.array([4.4, 10.9]), np.array([3.3, 2.6])
    own = np.zeros(NX * NY, np.int32)
    cells = np.empty(400, np.int64)
    rim = np.empty(400, np.int8)
    m = K.mark_solid(X, Y, R, NX, NY, True, True, own, cells, rim)
    ref = ReferenceMBB(NX, NY, FACES_PERIODIC, 0.8, particles={"x": X, "y": Y, "r": R,
                                                                "u": [0, 0], "v": [0, 0],
                                                                "w": [0, 0]})
    np.testing.assert_array_equal(own.reshape(NY, NX), ref.owners(ref.P))
    assert m == np.count_nonzero(own)
    # rim 0: the node's eight neighbours are solid nodes of its own particle
    grid = own.reshape(NY, NX)
    for k in range(m):
        y, x = divmod(int(cells[k]), NX)
        nb = [grid[(y + dy) % NY, (x + dx) % NX] for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
        if rim[k] == 0:
            assert all(v == grid[y, x] for v in nb)
    assert (rim[:m] == 0).any() and (rim[:m] == 1).any()
    K.clear_own(cells, m, own)
    assert not own.any()


def test_only_solid_nodes_with_a_link_are_overridden():
    """Solid nodes without a link are neither gathered nor rewritten (nothing
    they hold reaches a fluid node); the overridden ones are exactly the solid
    nodes with a fluid neighbour, with the newly covered ones."""
    parts = [disk(13.3, 11.2, 7.4, "prescribed", v=(0.05, 0.03)),
             disk(4.1, 4.6, 2.2, "fixed")]
    sc = scene(NX, NY, particles=parts, coupling={"type": "mbb"})
    sim = lbdem.Simulation(scene=sc)
    c = coupling_of(sim)
    for _ in range(3):
        sim.step()
        own = c.own[c.b].reshape(NY, NX)
        solid = own > 0
        link = np.zeros_like(solid)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                link |= ~np.roll(solid, (-dy, -dx), axis=(0, 1))
        listed = np.zeros(NX * NY, bool)
        listed[c.nodes[:c.ncur]] = True
        covered = c.nodes[:c.nn][c.ntype[:c.nn] == K.T_COVERED]
        expect = (solid & link).reshape(-1)
        expect[covered] = True
        np.testing.assert_array_equal(listed, expect)
        assert c.ncur < np.count_nonzero(solid)      # the disk of radius 7.4 has deep nodes


@pytest.mark.parametrize("collision", ["bgk", "trt"])
def test_fixed_halfway_equals_fluid_solid_nodes(collision):
    """A fixed disk with halfway links is the fluid's own solid-node bounce-back
    (geometry.build_tables(solid_mask=...), independent code): same populations
    at every fluid node, step after step."""
    from lbdem.plugins.fluid.lbm_d2q9 import geometry as G
    xc, yc, r = 12.3, 10.6, 5.2
    s1 = scene(NX, NY, collision=collision, force=(3e-5, 1e-5), boundaries=WALLS,
               particles=[disk(xc, yc, r)], coupling={"type": "mbb"})
    sim1 = lbdem.Simulation(s1)
    rho, ux, uy = random_state(sim1)
    s2 = scene(NX, NY, collision=collision, force=(3e-5, 1e-5), boundaries=WALLS)
    sim2 = lbdem.Simulation(s2)
    yy, xx = np.mgrid[0:NY, 0:NX]
    solid = (xx + 0.5 - xc) ** 2 + (yy + 0.5 - yc) ** 2 < r * r
    fl = sim2.fluid
    fl.tables = G.build_tables(NX, NY, fl.faces, solid_mask=solid, shape=fl.f.shape)
    fl.initialise(rho, ux, uy)
    for _ in range(8):
        sim1.step()
        sim2.step()
        np.testing.assert_allclose(natural(sim1)[:, ~solid], natural(sim2)[:, ~solid],
                                   rtol=0, atol=1e-14)
