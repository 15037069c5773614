"""ib: the parallel layout of the kernels (plugins/coupling/ib/kernels.py, module
docstring) against its NumPy twins and across thread counts and band splits.

* support nodes and stencils (kernels.bin_markers / band_nodes) against
  reference.support_reference: the distinct cells of the markers' delta
  stencils, sorted; every stencil point's node; the weights and their sum
  inside the domain (walls cut stencils, periodic axes wrap them);
* spreading (kernels.spread, a gather per row band in ascending marker order)
  against reference.spread_reference (``np.add.at``, the serial scatter order):
  the same node forces to the bit;
* one and two numba threads, and different row bands, give the same
  populations, forces and torques to the bit (no sum depends on how the work
  is split: every sum runs in a fixed order).

Scenes: many disks, several within a stencil width of each other (shared
support nodes), some across the periodic seams or next to the walls.
"""
import numba
import numpy as np
import pytest

import lbdem
from lbdem.plugins.coupling.ib import kernels as K
from lbdem.plugins.coupling.ib.reference import spread_reference, support_reference

from cpl_helpers import coupling_of, disk, random_state, scene

NX, NY = 44, 38
WALLS = {"x": "periodic", "y": {"low": {"type": "wall", "velocity": [0.01, 0.0]},
                                "high": "wall"}}


def _disks(seed=3, n=16):
    """Random disks, radius 2-4 cells, moving (prescribed) or fixed; pairs of them
    close together; kept off the y walls (they may overlap each other)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        r = rng.uniform(2.0, 4.0)
        if k % 4 == 1:                      # close to the previous disk
            x0, y0 = out[-1]["position"]
            x = (x0 + rng.uniform(6.5, 8.0)) % NX
            y = min(max(y0 + rng.uniform(-1.0, 1.0), r + 2.0), NY - r - 2.0)
        else:
            x = rng.uniform(0.0, NX)
            y = rng.uniform(r + 2.0, NY - r - 2.0)
        if k % 3 == 0:
            out.append(disk(x, y, r, "fixed"))
        else:
            out.append(disk(x, y, r, "prescribed", v=rng.uniform(-0.03, 0.03, 2),
                            omega=rng.uniform(-0.01, 0.01)))
    out.append(disk(0.4, NY / 2 + 0.3, 3.1, "fixed"))     # across the x seam
    out.append(disk(20.3, 3.0, 2.6, "fixed"))              # its stencils cut by a wall
    return out


def _sim(walls, threads=1, **cpl):
    sc = scene(NX, NY, force=(1e-5, -2e-5), boundaries=WALLS if walls else None,
               particles=_disks(), coupling={"type": "ib", **cpl}, run={"threads": threads})
    sim = lbdem.Simulation(scene=sc)
    random_state(sim)
    return sim


def _stencil_cells(c):
    """The cell of every stencil point of the last step's markers, from the
    kernels' band-local node ids (-1 where cut), and the markers' count."""
    nm = int(c._counts[0])
    w = c.width
    S = w * w
    mst = c._mks[3][:nm]
    j0 = mst[:, S].astype(np.int64)
    out = np.full((nm, S), -1, np.int64)
    for r in range(w):
        j = j0 + r
        j = j % c.ny if c.periodic[1] else np.where((j >= 0) & (j < c.ny), j, -1)
        ok = j >= 0
        off = np.zeros(nm, np.int64)
        off[ok] = c._breg[0, c._brow[j[ok]]]
        for i in range(w):
            local = mst[:, r * w + i].astype(np.int64)
            good = ok & (local >= 0)
            out[good, r * w + i] = c._un[off[good] + local[good]]
    return out, nm


@pytest.mark.parametrize("walls", [False, True])
@pytest.mark.parametrize("kernel,spreading", [("peskin3", "override"),
                                              ("peskin4", "force_field"),
                                              ("peskin2", "override")])
def test_support_and_spreading_match_numpy_twins(walls, kernel, spreading):
    sim = _sim(walls, kernel=kernel, spreading=spreading)
    c = coupling_of(sim)
    for _ in range(3):
        sim.step()
    cells, nm = _stencil_cells(c)
    mk, mw = c._mks[0][:, :nm], c._mks[2][:nm]
    w = c.width
    ref_cells, ref_w, ref_nodes, ref_tot = support_reference(mk[0], mk[1], w, NX, NY,
                                                             *c.periodic)
    # the support nodes: the distinct stencil cells, sorted; every stencil point's node
    np.testing.assert_array_equal(c.unodes, ref_nodes)
    np.testing.assert_array_equal(cells, ref_cells)
    assert len(ref_nodes) < (ref_cells >= 0).sum()          # some nodes are shared
    # the weights (phi_x phi_y) and their sum inside the domain
    got_w = (mw[:, K.M_WY:K.M_WY + w][:, :, None] * mw[:, K.M_WX:K.M_WX + w][:, None, :])
    np.testing.assert_allclose(got_w.reshape(nm, -1), ref_w, rtol=0, atol=1e-15)
    np.testing.assert_allclose(mw[:, K.M_TOT], ref_tot, rtol=1e-14)
    if walls and w > 2:
        assert (ref_cells < 0).any() and ref_tot.min() < 1.0 - 1e-3
    # spreading: the gather per band in marker order is the serial scatter, to the bit
    fx, fy = spread_reference(ref_cells, got_w.reshape(nm, -1), mw[:, K.M_A], mw[:, K.M_B],
                              ref_nodes)
    np.testing.assert_array_equal(c._nd[:c.nu, K.N_FX], fx)
    np.testing.assert_array_equal(c._nd[:c.nu, K.N_FY], fy)
    assert np.abs(fx).max() > 0


def _run(walls, threads, steps=4, bands=None, **cpl):
    prev = numba.get_num_threads()
    try:
        sim = _sim(walls, threads, **cpl)
        c = coupling_of(sim)
        if bands is not None:
            c._bls = np.zeros(bands + 1, np.int64)
            c._fast = None
        for _ in range(steps):
            sim.step()
        return (sim.fluid.f.copy(), c.force.copy(), c.torque.copy(), c.noslip_error,
                int(c._counts[2]))
    finally:
        numba.set_num_threads(prev)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
@pytest.mark.parametrize("walls,cpl", [(False, {}),
                                       (True, {"spreading": "force_field", "iterations": 2})])
def test_one_and_two_threads_agree_to_the_bit(walls, cpl):
    one = _run(walls, 1, **cpl)
    two = _run(walls, 2, **cpl)
    for a, b in zip(one[:4], two[:4]):
        np.testing.assert_array_equal(a, b)


def test_row_bands_do_not_change_the_result():
    """The bands only split the work: one band, three, or the default
    (``K.BANDS`` at most) give the same step to the bit."""
    ref = _run(True, 1)
    assert ref[4] > 3
    for bands in (1, 3):
        got = _run(True, 1, bands=bands)
        assert got[4] <= bands
        for a, b in zip(ref[:4], got[:4]):
            np.testing.assert_array_equal(a, b)
