"""Co-scheduled steps (lbdem.cotask): a coupling's geometry and post calls made
on the last thread of the fluid step's parallel region, beside the sweep of the
other rows. Every cell is computed as in the usual step (the AA pattern gives
each cell its own nine slots), so the figures must be those of the usual step
and the coupling's usual calls, to the bit: the fluid kernel against the usual
step with do-nothing tasks, each coupling model (imb, mbb, ib) against itself
with the co-scheduling off, including the steps where it hands over to the usual path.
The block split (``_segment``), the balance and the task's rows against NumPy.
"""
import numba
import numpy as np
import pytest

import lbdem
from lbdem import argpack
from lbdem import cotask as CT
from lbdem.plugins.coupling.imb import kernels as IK
from lbdem.plugins.coupling import common as CC
from lbdem.plugins.fluid.lbm_d2q9 import kernels as FK
from lbdem.plugins.fluid.lbm_d2q9 import reference as FR
from lbdem.jitcache import ensure_cached

from cpl_helpers import coupling_of, disk, natural, random_state, scene

two_threads = pytest.mark.skipif(
    numba.config.DISABLE_JIT or numba.config.NUMBA_NUM_THREADS < 2,
    reason="a co-scheduled step needs compiled kernels and two numba threads (CI has two "
           "cores); the usual step it replaces is tested everywhere else")


def _threads(monkeypatch, n):
    def set_threads(self, threads):
        numba.set_num_threads(n)
        return n
    monkeypatch.setattr(lbdem.Simulation, "_set_threads", set_threads)


# -- do-nothing tasks for the fluid kernel alone -------------------------------------
ROWS_SPEC = ("i8[:]", "i8", "i8")
_ROWS_TABLE = argpack.SLOTS * len(ROWS_SPEC)


def _rows_fixed(p):
    """rows: writes the table's lo, hi into its control array."""
    t = numba.carray(p, (_ROWS_TABLE,))
    ctl = argpack.array1(t, 0, np.int64)
    ctl[CT.LO] = argpack.integer(t, 1)
    ctl[CT.HI] = argpack.integer(t, 2)
    return 0


def _nothing(p):
    return 0


def _fails(p):
    return -1


def _fluid(walls, tau=0.7):
    bnd = {"x": "wall", "y": "wall"} if walls else None
    sim = lbdem.Simulation(scene(30, 64, tau=tau, boundaries=bnd, force=(2e-7, -4e-7)))
    random_state(sim, seed=3)
    return sim.fluid


def _cosched(fl, lo, hi, pre=_nothing, rows_L=0, skip=None):
    """One co-scheduled step of ``fl`` with do-nothing tasks (``pre`` may fail)
    and the cells ``skip`` (runs, as for skip_next_step) left out."""
    a = fl.skip_buffers(64)
    if skip is not None:
        k, _ = FK.split_spans(a[0], a[1], skip, len(skip), a[2], a[3], a[4], a[5])
        a[6][0] = k
    ctl = CT.control(2)
    ctl[CT.ROWS] = rows_L
    rows = argpack.ArgPack(ROWS_SPEC, (ctl, lo, hi))
    tab = np.zeros(1, np.int64)
    task = CT.task_array((CT.task_address(_rows_fixed), rows.table),
                         (CT.task_address(pre), tab, tab),
                         (CT.task_address(_nothing), tab, tab))
    args = fl._cosched_args(task, ctl)[fl.parity]
    # from numba's cache, as the fluid calls it (lbdem.jitcache: a fresh compile of
    # a parallel fastmath kernel differs from the cached code in the last bits)
    ensure_cached([(fl.kernels.cosched, args + (0, 0))])
    code = fl.kernels.cosched(*args, 0, fl.parity)
    return code, ctl, args


@two_threads
@pytest.mark.parametrize("walls", [False, True])
@pytest.mark.parametrize("parity", [0, 1])
@pytest.mark.parametrize("block", [(20, 30, 0), (0, 9, 0), (50, 64, 0), (20, 30, 40)])
@pytest.mark.parametrize("skipping", [False, True])
def test_cosched_kernel_is_the_usual_step(monkeypatch, walls, parity, block, skipping):
    """The fluid's co-scheduled kernel with tasks that do nothing: the same
    populations as its usual step, to the bit, for every block position (grid
    edges included), both parities, with and without cells left out."""
    _threads(monkeypatch, 2)
    lo, hi, L = block
    skip = np.array([[lo + 2, 5, 9], [lo + 3, 6, 12]], np.int64) if skipping else None
    out = []
    for co in (True, False):
        fl = _fluid(walls)
        if parity:
            fl._step()
        if co:
            code, ctl, _ = _cosched(fl, lo, hi, rows_L=L, skip=skip)
            assert code == CT.DONE_CODE and ctl[CT.DONE] == 1
            a, n = ctl[CT.FIRST], ctl[CT.BLOCK]
            assert a <= lo and a + n >= hi and (L == 0 or n == L)
            fl.parity = 1 - fl.parity
        else:
            if skipping:
                fl.skip_next_step(skip, len(skip))
            fl._step()
        out.append(fl.f.copy())
    assert np.array_equal(out[0], out[1])


@two_threads
def test_cosched_kernel_hands_over_and_refuses(monkeypatch):
    """``pre`` failing: the block is left as it was and mode 1 then sweeps it
    alone, which ends as the usual step; rows wider than a thread's share: the
    step is refused, nothing is touched."""
    _threads(monkeypatch, 2)
    fl = _fluid(True)
    f0 = fl.f.copy()
    code, ctl, args = _cosched(fl, 20, 30, pre=_fails)
    assert code == CT.PRE_FAILED_CODE and ctl[CT.FAILED] == 1 and ctl[CT.RAN] == 0
    a, n = ctl[CT.FIRST], ctl[CT.BLOCK]
    # the block's own cells untouched (a row of the block away from its edges:
    # the odd parity would see its neighbours' writes only at the edges)
    assert np.array_equal(fl.f[:, a + 1:a + n - 1, :], f0[:, a + 1:a + n - 1, :])
    assert not np.array_equal(fl.f, f0)
    assert fl.kernels.cosched(*args, 1, fl.parity) == CT.DONE_CODE
    ref = _fluid(True)
    ref._step()
    assert np.array_equal(fl.f, ref.f)
    fl2 = _fluid(True)
    code, ctl, _ = _cosched(fl2, 0, 40)
    assert code == CT.REFUSED_CODE and ctl[CT.REFUSED] == 1
    assert np.array_equal(fl2.f, f0)


def test_block_parts_partition_the_grid():
    """``_segment``: the parts of all work items cover every bulk span and
    special cell of the grid once, whatever the block, the threads and the
    rows left out (NumPy: a count per span and per cell)."""
    rng = np.random.default_rng(11)
    for _ in range(300):
        ny = int(rng.integers(8, 60))
        nt = int(rng.integers(2, 5))
        spans_per_row = rng.integers(0, 3, ny)
        row_start = np.concatenate([[0], np.cumsum(spans_per_row)]).astype(np.int64)
        cells_per_row = rng.integers(0, 4, ny)
        cell_row = np.concatenate([[0], np.cumsum(cells_per_row)]).astype(np.int64)
        L = int(rng.integers(1, ny + 1))
        a = int(rng.integers(0, ny - L + 1))
        b = a + L
        m = ny - L
        with_skip = bool(rng.integers(0, 2)) and L >= 1
        if with_skip:
            ylo = int(rng.integers(a, b))
            yhi = int(rng.integers(ylo + 1, b + 1))
            first, k = 1000, 1000 + int(row_start[yhi] - row_start[ylo])
        else:
            ylo = yhi = first = k = 0
        span_seen = np.zeros(row_start[-1], np.int64)
        cur_seen = 0
        cell_seen = np.zeros(cell_row[-1], np.int64)
        for it in range(nt):
            task = it == nt - 1
            v0, v1 = it * m // (nt - 1), (it + 1) * m // (nt - 1)
            if not task and m == 0:
                continue
            for g in range(3):
                from_cur, s0, s1, k0, k1 = FK._segment(g, task, a, b, v0, v1, L, k, ylo, yhi,
                                                       first, row_start, cell_row)
                if from_cur:
                    cur_seen += s1 - s0
                else:
                    span_seen[s0:s1] += 1
                cell_seen[k0:k1] += 1
        if with_skip:
            # the rows ylo..yhi-1 come from cur, not from the spans
            expect = np.ones_like(span_seen)
            expect[row_start[ylo]:row_start[yhi]] = 0
            assert np.array_equal(span_seen, expect)
            assert cur_seen == k - first
        else:
            assert np.all(span_seen == 1) and cur_seen == 0
        assert np.all(cell_seen == 1)


def test_balance_against_numpy():
    """``balance_block`` against its NumPy twin, and its direction: a task
    thread that finishes late gets fewer rows, one that finishes early more."""
    rng = np.random.default_rng(5)
    for _ in range(500):
        nt = int(rng.integers(2, 5))
        ny = int(rng.integers(20, 2000))
        L = int(rng.integers(1, ny))
        ctl = CT.control(nt)
        cycles = rng.uniform(1e4, 1e7, nt)
        ctl[CT.CYCLES:CT.CYCLES + nt] = cycles.astype(np.int64)
        got = FK.balance_block(ctl, ny, L, nt)
        assert got == FR.balance_block_reference(ctl[CT.CYCLES:CT.CYCLES + nt], ny, L)
        assert 1 <= got <= ny
    ctl = CT.control(2)
    ctl[CT.CYCLES:CT.CYCLES + 2] = (1_000_000, 2_000_000)     # the task thread late
    assert FK.balance_block(ctl, 800, 400, 2) < 400
    ctl[CT.CYCLES:CT.CYCLES + 2] = (2_000_000, 1_000_000)     # early
    assert FK.balance_block(ctl, 800, 400, 2) > 400


def test_task_rows_hold_every_covered_cell(monkeypatch):
    """imb's ``task_rows`` against its NumPy twin, and every cell the coupling
    covers lies in its rows (disks at random heights, walls and periodic)."""
    _threads(monkeypatch, 1)
    rng = np.random.default_rng(2)
    for periodic in (False, True):
        for _ in range(6):
            r = rng.uniform(2.0, 7.0, 2)
            y = rng.uniform(r + 1.0, 60.0 - r - 1.0)
            parts = [disk(10.3, y[0], r[0], "prescribed", v=(0.0, 0.05)),
                     disk(26.1, y[1], r[1], "prescribed", v=(0.0, -0.05))]
            bnd = None if periodic else {"x": "wall", "y": "wall"}
            sim = lbdem.Simulation(scene(40, 60, boundaries=bnd, particles=parts,
                                         coupling={"type": "imb"}))
            sim.run(2)
            c = coupling_of(sim)
            pa = c.p
            ctl = CT.control(2)
            m = IK.TASK_ROW_MARGIN
            code = CC.task_rows(pa.y, pa.radius, 1.0 / sim.units.dx, sim.ny, periodic, m, ctl,
                                CT.LO, CT.HI)
            ref = CC.task_rows_reference(pa.y, pa.radius, 1.0 / sim.units.dx, sim.ny, periodic,
                                         m)
            assert (code == 0) == (ref is not None)
            if ref is None:
                continue
            lo, hi = ref
            assert (ctl[CT.LO], ctl[CT.HI]) == (lo, hi)
            rows = c.ucell[:c.nu] // sim.nx
            assert rows.min() >= lo + 1 and rows.max() < hi - 1
    # a disk across a periodic y border: refused
    ctl = CT.control(2)
    assert CC.task_rows(np.array([1.0]), np.array([3.0]), 1.0, 60, True, 3, ctl, CT.LO,
                        CT.HI) == 1


def _run(monkeypatch, model, parts, steps, co, bnd, options=None, **kw):
    _threads(monkeypatch, 2)
    sim = lbdem.Simulation(scene(40, 96, boundaries=bnd, particles=parts,
                                 coupling={"type": model, **(options or {})}, **kw))
    c = coupling_of(sim)
    if not co:
        c._ctl = None
        c._fast = None
    random_state(sim, seed=4, du=0.01)
    sim.run(steps)
    hist = c._history[:c._nhist].copy() if c._history is not None else None
    return sim, c, (natural(sim).copy(), c.force.copy(), c.torque.copy(), hist,
                    c.p.y.copy())


WALLS = {"x": "wall", "y": "wall"}
MOVING = [disk(12.3, 30.2, 6.4, "prescribed", v=(0.02, 0.08), omega=0.01),
          disk(27.1, 55.0, 4.3, "prescribed", v=(-0.02, -0.07), omega=-0.02)]
CASES = {
    # disks moving across rows (imb: the left-out cells' rows change during the run)
    "walls": (MOVING, WALLS, {}),
    # TRT, a body force, periodic
    "trt": (MOVING, None, {"collision": "trt", "tau": 0.65, "force": (2e-7, -1e-7)}),
    # boxes that come to overlap (imb: the usual path for those steps, its pre fails)
    "touching": ([disk(20.2, 40.3, 6.1, "prescribed", v=(0.0, 0.08)),
                  disk(20.7, 54.1, 5.2, "prescribed", v=(0.0, -0.08))], WALLS, {}),
    # a disk across the periodic y border: refused (the usual calls)
    "wrap": ([disk(12.3, 2.5, 5.1, "prescribed", v=(0.02, 0.08)),
              disk(27.1, 50.7, 4.3, "prescribed", v=(-0.02, -0.07))], None, {}),
    # fixed disks (mbb, ib: the geometry kept from step to step)
    "fixed": ([disk(12.3, 30.2, 6.4), disk(27.1, 55.0, 4.3)], WALLS, {}),
}
#: the options each model is run with besides its defaults (the ones that reach
#: furthest from the disk)
OPTIONS = {"imb": [{}], "mbb": [{}, {"links": "bouzidi_quadratic", "refill": "extrapolation"}],
           "ib": [{}, {"kernel": "peskin4", "iterations": 3}]}
RUNS = [(m, c, k) for m in OPTIONS for c in CASES for k in range(len(OPTIONS[m]))
        if not (m == "imb" and c == "fixed")]


@two_threads
@pytest.mark.parametrize("model, case, k", RUNS)
def test_co_scheduled_to_the_bit(monkeypatch, model, case, k):
    """Each model with its calls co-scheduled against the same model with them
    made as usual: populations, force, torque, force history, particle
    positions, to the bit; the steps were co-scheduled, handed over or refused
    as the case says."""
    parts, bnd, kw = CASES[case]
    opts = OPTIONS[model][k]
    steps = 14
    sim, c, got = _run(monkeypatch, model, parts, steps, True, bnd, opts, **kw)
    ctl = c._ctl
    assert ctl is not None
    done, refused, failed = ctl[CT.DONE], ctl[CT.REFUSED], ctl[CT.FAILED]
    # after two refused or failed steps in a row the fluid waits CO_RETRY_STEPS
    assert done + refused + failed + ctl[CT.WAITED] == steps
    assert c.summary_entries(sim)["coupling"]["co_scheduled"] == {
        "steps": done, "refused": refused, "handed_over": failed, "waiting": ctl[CT.WAITED]}
    if case == "wrap":
        assert refused == 2 and ctl[CT.WAITED] == steps - 2
    elif case == "touching" and model == "imb":
        assert failed >= 2 and done > 0 and ctl[CT.WAITED] > 0
    else:
        # at most the first step on the usual path (buffers grown there)
        assert done >= steps - 1
    _, c2, want = _run(monkeypatch, model, parts, steps, False, bnd, opts, **kw)
    assert c2._ctl is None
    for a, b in zip(got, want):
        if a is None:
            assert b is None
        else:
            assert np.array_equal(a, b)


def test_not_co_scheduled_on_one_thread(monkeypatch):
    _threads(monkeypatch, 1)
    parts = CASES["walls"][0]
    sim = lbdem.Simulation(scene(40, 96, boundaries=WALLS, particles=parts,
                                 coupling={"type": "imb"}))
    assert coupling_of(sim)._ctl is None and not sim.fluid.can_co_schedule()
