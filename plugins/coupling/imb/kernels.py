"""IMB kernels (numba): the solid-fraction field with particle slots, the
Noble-Torczynski collision of the covered cells, the per-particle reduction.

Immersed moving boundary / partially saturated cells [NobleTorczynski1998;
paper sec. 4]. In a cell of solid fraction eps the collision is (paper eq. 22,
with several particles p sharing the cell [Owen2011])::

    f*_i = f_i + (1 - B) (f^c_i - f_i) + sum_p B_p Omega^s_{p,i}

* ``f^c``: the fluid's own collision of the cell (``lbdem.lbm.collide``, BGK
  or TRT with its forcing), so ``(1 - B)(f^c - f) = -(1 - B)[omega (f - f^eq) - S]``;
* ``B = B(eps, tau)`` (paper eq. 19, ``B2``) or ``B = eps`` (``B1``), with
  ``eps = min(1, sum_p eps_p)``; particle p's share ``B_p = B eps_p / sum_q eps_q``
  (the shares add up to B, the total is capped at 1);
* ``Omega^s_p``, with ``u`` the cell's fluid velocity (Guo-shifted as in the
  fluid) and ``u_s = U_p + W_p x (x - X_p)`` the particle's velocity at the
  cell centre:

  - ``nebb`` (paper eq. 23): ``f_{-i} - f_i + f^eq_i(rho, u_s) - f^eq_{-i}(rho, u)``,
  - ``superposition`` [Holdych1998]: ``f^eq_i(rho, u_s) - f_i + n_i`` with ``n``
    the non-equilibrium ``f - f^eq(rho, u)`` relaxed as the fluid does (BGK
    ``(1 - omega) n``; TRT its even part with omega+, its odd part with omega-),
  - ``equilibrium_swap``: ``f^eq_i(rho, u_s) - f_i``.

  All three conserve mass (``sum_i Omega^s_i = 0``).

  Deep interior: a cell whose 3 x 3 neighbourhood lies inside one of its
  particles (the block's farthest corner within R) uses ``equilibrium_swap``
  whatever the option. With ``nebb`` at B = 1 the non-equilibrium part is
  bounced and never damped, and inside a rotating disk an interior density
  mode grows until the run blows up (measured: R = 16 cells, Omega R = 0.02,
  after about 15000 steps). Their momentum change is counted in the force, so
  the momentum balance stays exact.

Force on particle p from the cell (lattice units, momentum per step):
``F_p = -B_p sum_i Omega^s_{p,i} e_i`` over all directions (``standard``:
exactly the momentum the solid term takes from the fluid), or only over the
directions whose neighbour ``x + e_i`` is a fluid cell (``paper``, eq. 24;
a neighbour counts as solid where its solid fraction is > 0 or where it lies
beyond a non-periodic domain face). Torque about the particle centre:
``sum (x_cell - X_p) x F_p,cell`` (minimum image on periodic axes).

Body force: the fluid part of a cell gets ``(1 - B)`` of it (the fluid's
source term is inside ``f^c``), so the momentum a uniform body force ``g``
puts into the fluid per step is ``g * sum_cells (1 - B)``.

Data layout (the PSM layout of waLBerla's ``partially_saturated_cells_method``):

* the solid-fraction strategy's per-particle lists (CSR: ``cells``,
  ``fracs``; ``owner[e]`` the particle of entry e);
* a cell field ``ns`` (uint8, flat ``y * nx + x``): how many particles cover
  the cell, and ``sent`` (int32, (cells, SLOTS)): their list entries, in
  particle order (:func:`map_field`, serial scatter: the slot order, and so
  every sum, is the same with any thread count);
* the covered cells as row runs of ordinary bulk cells (the fluid leaves them
  out of its sweep, ``take_over_cells``: their populations are still the
  pre-collision ones when :func:`collide_covered` reads them in place) and a
  list of the other covered cells (next to a wall or on the domain border:
  the fluid sweeps them, so their pre-collision populations are gathered
  before the fluid step, :func:`gather_special`);
* per list entry its force and torque ``fe`` (entries, 3), written by the
  cell that holds the entry; :func:`reduce_forces` sums each particle's
  entries in list order (parallel over particles, deterministic).

Each kernel has a NumPy twin in ``reference.py`` (the whole step there,
:class:`~.reference.ReferenceIMB`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lbdem.lbm import CX, CY, OPPOSITE, P_GX, P_GY, P_OMEGA_MINUS, P_OMEGA_PLUS, P_SHIFT, W
from lbdem.lbm import collide
from lbdem.plugins.coupling.common import offset_min_image

OP_NEBB, OP_SUPERPOSITION, OP_EQUILIBRIUM_SWAP = 0, 1, 2
OPERATORS = {"nebb": OP_NEBB, "superposition": OP_SUPERPOSITION,
             "equilibrium_swap": OP_EQUILIBRIUM_SWAP}
FORCE_STANDARD, FORCE_PAPER = 0, 1
FORCES = {"standard": FORCE_STANDARD, "paper": FORCE_PAPER}
WEIGHT_B1, WEIGHT_B2 = 1, 2
WEIGHTINGS = {"B1": WEIGHT_B1, "B2": WEIGHT_B2}
#: solid fraction from which a cell counts as fully covered
FULL = 1.0 - 1e-12
#: particles a cell can hold (non-overlapping disks of radius >= 1 cell meet at
#: most four to a cell: four disks in square packing around the cell)
SLOTS = 4

#: the integer parameters of :func:`collide_covered`, indices of ``ip``
(I_NX, I_NY, I_NYA, I_NXA, I_PX, I_PY, I_PARITY, I_OP, I_FMODE, I_WMODE, I_RELAX,
 I_FORCING) = range(12)
N_IP = 12

#: ``counts`` of :func:`map_field`: covered cells, row runs, other covered
#: cells, entries beyond SLOTS (dropped), first row, rows
(C_NU, C_NRUNS, C_NSPEC, C_OVER, C_Y0, C_NROWS) = range(6)


@njit(cache=True, inline="always")
def weight(eps, tau, mode):
    """Paper eq. 19 (B2) or B = eps (B1)."""
    if mode == WEIGHT_B1:
        return eps
    a = tau - 0.5
    return eps * a / ((1.0 - eps) + a)


@njit(cache=True)
def weight_kernel(eps, tau, mode):
    """:func:`weight` as a callable kernel (tests)."""
    return weight(eps, tau, mode)


@njit(cache=True, inline="always")
def _feq(rho, ux, uy, out):
    """``out[q] = f^eq_q(rho, u)`` (paper eq. 4), D2Q9 order."""
    base = 1.0 - 1.5 * (ux * ux + uy * uy)
    for q in range(9):
        cu = 3.0 * (CX[q] * ux + CY[q] * uy)
        out[q] = W[q] * rho * (base + cu + 0.5 * cu * cu)


@njit(cache=True)
def entry_owner(offsets, ids, owner, start, first, last):
    """``owner[start + e] = ids[p]`` for the entries of list p (CSR ``offsets``),
    and particle ``ids[p]``'s entry range ``[first, last)`` (global entry
    indices): the per-particle ranges of :func:`reduce_forces`."""
    for p in range(offsets.shape[0] - 1):
        a = start + offsets[p]
        b = start + offsets[p + 1]
        for e in range(a, b):
            owner[e] = ids[p]
        first[ids[p]] = a
        last[ids[p]] = b


@njit(cache=True)
def ordinary_mask(kind):
    """uint8 (ny * nx): 1 where the fluid's cell is an ordinary bulk cell
    (``kind == -1``: the AA rule without wrap, a cell the fluid can leave out)."""
    ny, nx = kind.shape
    out = np.zeros(ny * nx, np.uint8)
    for y in range(ny):
        for x in range(nx):
            if kind[y, x] == -1:
                out[y * nx + x] = 1
    return out


@njit(cache=True)
def _scatter(cells, m, nx, ns, sent, ucell, counts):
    """Clear the previous step's cells, put every entry into the next free slot
    of its cell (serial, entry order); returns the first and last row covered."""
    for u in range(counts[C_NU]):
        ns[ucell[u]] = 0
    nu = 0
    over = 0
    ylo = 1 << 62
    yhi = -1
    for e in range(m):
        c = cells[e]
        k = ns[c]
        if k == 0:
            ucell[nu] = c
            nu += 1
            y = c // nx
            ylo = min(ylo, y)
            yhi = max(yhi, y)
        if k < SLOTS:
            sent[c, k] = e
            ns[c] = k + 1
        else:
            over += 1
    counts[C_NU] = nu
    counts[C_OVER] = over
    return ylo, yhi


@njit(cache=True, parallel=True)
def _row_counts(ns, ordinary, nx, ylo, nrows, rowtab):
    """Per row: its runs of covered ordinary cells and its other covered cells
    (``rowtab[r + 1]``). Branch-free: a run starts where a covered ordinary cell
    follows one that is not (the branchy form cost ten times more)."""
    for r in prange(nrows):
        row = (ylo + r) * nx
        nr = 0
        nsp = 0
        prev = 0
        for x in range(nx):
            c = row + x
            cov = 1 if ns[c] != 0 else 0
            cur = cov & ordinary[c]
            nr += cur & (1 - prev)
            nsp += cov - cur
            prev = cur
        rowtab[r + 1, 0] = nr
        rowtab[r + 1, 1] = nsp


@njit(cache=True, parallel=True)
def _row_fill(ns, ordinary, nx, ylo, nrows, rowtab, runs, spec):
    """Per row: its runs ``(row, first, last column)``, by decreasing column
    (the order in which the fluid's ``split_spans`` inserts them cheapest),
    and its other covered cells, at the offsets of ``rowtab``."""
    for r in prange(nrows):
        y = ylo + r
        row = y * nx
        k = rowtab[r + 1, 0]
        s = rowtab[r, 1]
        x = 0
        while x < nx:
            c = row + x
            if ns[c] == 0:
                x += 1
                continue
            if not ordinary[c]:
                spec[s] = c
                s += 1
                x += 1
                continue
            start = x
            while x < nx and ns[row + x] != 0 and ordinary[row + x]:
                x += 1
            k -= 1
            runs[k, 0] = y
            runs[k, 1] = start
            runs[k, 2] = x - 1


@njit(cache=True)
def map_field(cells, m, nx, ordinary, field, runs, spec, rowtab, counts):
    """The covered cells of this step, from the list entries ``cells[:m]``.

    ``field = (ns, sent, ucell)``: first the cells of the previous step
    (``ucell[:counts[C_NU]]``) are cleared, then every entry e is put into
    the next free slot of its cell (serial, in entry order) and the covered
    cells listed in ``ucell`` (entries past ``SLOTS`` per cell are dropped and
    counted). Then, parallel over the rows that hold covered cells: the row
    runs of ordinary cells ``runs[k] = (row, first, last column)`` (inclusive;
    each row's runs by decreasing column) and the other covered cells
    ``spec`` (flat index). ``rowtab`` (rows + 1, 2): per row its first run and
    first special cell. ``runs``, ``spec``: at least ``m`` rows. Sets
    ``counts`` (C_* indices)."""
    ns, sent, ucell = field
    ylo, yhi = _scatter(cells, m, nx, ns, sent, ucell, counts)
    if counts[C_NU] == 0:
        counts[C_NRUNS] = 0
        counts[C_NSPEC] = 0
        counts[C_Y0] = 0
        counts[C_NROWS] = 0
        return
    nrows = yhi - ylo + 1
    counts[C_Y0] = ylo
    counts[C_NROWS] = nrows
    _row_counts(ns, ordinary, nx, ylo, nrows, rowtab)
    rowtab[0, 0] = 0
    rowtab[0, 1] = 0
    for r in range(nrows):
        rowtab[r + 1, 0] += rowtab[r, 0]
        rowtab[r + 1, 1] += rowtab[r, 1]
    counts[C_NRUNS] = rowtab[nrows, 0]
    counts[C_NSPEC] = rowtab[nrows, 1]
    _row_fill(ns, ordinary, nx, ylo, nrows, rowtab, runs, spec)


@njit(cache=True)
def gather_special(fl, spec, nspec, parity, nx, tables, gbuf):
    """Before the fluid step: the pre-collision populations of the covered
    cells that the fluid sweeps itself (``spec[:nspec]``, cells with a row of
    the fluid's link tables ``tables = (kind, rd_t, wr_t, corr_t, zh_type)``)
    into ``gbuf`` (nspec, 9). Returns -1, or the index of the first cell that
    is a Zou-He node of an open face (a coupling must not override it)."""
    kind, rd_t, wr_t, corr_t, zh_type = tables
    for s in range(nspec):
        c = spec[s]
        y = c // nx
        k = kind[y, c - y * nx]
        if k < 0:
            # a solid node of the fluid's own tables: never updated
            continue
        if zh_type[k] != 0:
            return s
        for q in range(9):
            gbuf[s, q] = fl[rd_t[parity, k, q]]
    return -1


@njit(cache=True, inline="always")
def _covered_by(ns, xn, yn, nx, ny, px, py):
    """1.0 when the neighbour (xn, yn) is not a fluid cell for the paper's
    force: a solid fraction > 0 there, or beyond a non-periodic face."""
    if xn < 0 or xn >= nx:
        if not px:
            return 1.0
        xn = xn % nx
    if yn < 0 or yn >= ny:
        if not py:
            return 1.0
        yn = yn % ny
    return 1.0 if ns[yn * nx + xn] != 0 else 0.0


@njit(cache=True, inline="always")
def _eq9(rho, ux, uy):
    """``f^eq_0..8(rho, u)`` (paper eq. 4) as nine scalars, by opposite pairs:
    ``w rho (1 - 3/2 u^2 + (c.u)^2 / 2) +- w rho c.u`` with c.u = 3 (c . u)."""
    base = 1.0 - 1.5 * (ux * ux + uy * uy)
    r1 = W[1] * rho
    r2 = W[5] * rho
    ca = 3.0 * ux
    cb = 3.0 * uy
    cc = ca + cb
    cd = cb - ca
    sa = r1 * (base + 0.5 * ca * ca)
    sb = r1 * (base + 0.5 * cb * cb)
    sc = r2 * (base + 0.5 * cc * cc)
    sd = r2 * (base + 0.5 * cd * cd)
    return (W[0] * rho * base, sa + r1 * ca, sb + r1 * cb, sa - r1 * ca, sb - r1 * cb,
            sc + r2 * cc, sd + r2 * cd, sc - r2 * cc, sd - r2 * cd)


@njit(cache=True, inline="always")
def _single(f0, f1, f2, f3, f4, f5, f6, f7, f8, e, x, y, ent, lp, ip, par, tau, fe):
    """:func:`_cell` for a cell of one particle with the standard force and the
    ``nebb`` or ``equilibrium_swap`` operator (most covered cells), on scalars:
    the same equations, the force from its closed form
    ``sum_i Omega^s_i e_i`` (nebb: ``rho (u_s + u) - 2 j``; swap and the deep
    interior: ``rho u_s - j``). Returns the nine populations and B."""
    fracs, owner, _ = ent
    nx = ip[I_NX]
    ny = ip[I_NY]
    p = owner[e]
    eps = fracs[e]
    rho = f0 + f1 + f2 + f3 + f4 + f5 + f6 + f7 + f8
    jx = f1 - f3 + f5 - f6 - f7 + f8
    jy = f2 - f4 + f5 + f6 - f7 - f8
    dx, dy = offset_min_image(x + 0.5, y + 0.5, lp[0, p], lp[1, p], nx, ny, ip[I_PX] != 0,
                              ip[I_PY] != 0)
    us = lp[2, p] - lp[4, p] * dy
    vs = lp[3, p] + lp[4, p] * dx
    e0, e1, e2, e3, e4, e5, e6, e7, e8 = _eq9(rho, us, vs)
    deep = False
    if eps >= FULL:
        ax = abs(dx) + 1.5
        ay = abs(dy) + 1.5
        deep = ax * ax + ay * ay <= lp[5, p] * lp[5, p]
    if deep:
        # B = 1: f* = f + (f^eq(u_s) - f) = f^eq(u_s)
        fx = jx - rho * us
        fy = jy - rho * vs
        fe[e, 0] = fx
        fe[e, 1] = fy
        fe[e, 2] = dx * fy - dy * fx
        return e0, e1, e2, e3, e4, e5, e6, e7, e8, 1.0
    B = weight(eps, tau, ip[I_WMODE])
    keep = 1.0 - B
    gx = par[P_GX]
    gy = par[P_GY]
    o0, o1, o2, o3, o4, o5, o6, o7, o8 = collide(
        f0, f1, f2, f3, f4, f5, f6, f7, f8, gx, gy, par, ip[I_RELAX], ip[I_FORCING])
    if ip[I_OP] == OP_NEBB:
        shift = par[P_SHIFT]
        ux = (jx + shift * gx) / rho
        uy = (jy + shift * gy) / rho
        g0, g1, g2, g3, g4, g5, g6, g7, g8 = _eq9(rho, ux, uy)
        m0 = e0 - g0
        m1 = f3 - f1 + e1 - g3
        m3 = f1 - f3 + e3 - g1
        m2 = f4 - f2 + e2 - g4
        m4 = f2 - f4 + e4 - g2
        m5 = f7 - f5 + e5 - g7
        m7 = f5 - f7 + e7 - g5
        m6 = f8 - f6 + e6 - g8
        m8 = f6 - f8 + e8 - g6
        sx = rho * (us + ux) - 2.0 * jx
        sy = rho * (vs + uy) - 2.0 * jy
    else:
        m0 = e0 - f0
        m1 = e1 - f1
        m2 = e2 - f2
        m3 = e3 - f3
        m4 = e4 - f4
        m5 = e5 - f5
        m6 = e6 - f6
        m7 = e7 - f7
        m8 = e8 - f8
        sx = rho * us - jx
        sy = rho * vs - jy
    fx = -B * sx
    fy = -B * sy
    fe[e, 0] = fx
    fe[e, 1] = fy
    fe[e, 2] = dx * fy - dy * fx
    return (f0 + keep * (o0 - f0) + B * m0, f1 + keep * (o1 - f1) + B * m1,
            f2 + keep * (o2 - f2) + B * m2, f3 + keep * (o3 - f3) + B * m3,
            f4 + keep * (o4 - f4) + B * m4, f5 + keep * (o5 - f5) + B * m5,
            f6 + keep * (o6 - f6) + B * m6, f7 + keep * (o7 - f7) + B * m7,
            f8 + keep * (o8 - f8) + B * m8, B)


@njit(cache=True)
def _cell(work, x, y, ns, sent, ent, lp, ip, par, tau):
    """The IMB collision of cell (x, y): ``work`` (5, 9) rows ``f`` (the nine
    pre-collision populations, in), ``out`` (post-collision, out) and three
    scratch rows; each of its entries' force and torque into ``ent[2]`` (fe).
    Returns the cell's B. Every case (several particles,
    every operator, both forces); not inlined: compiled once for the runs and
    the special cells (the common cells take :func:`_single`)."""
    f = work[0]
    out = work[1]
    feq = work[2]
    feqs = work[3]
    om = work[4]
    fracs, owner, fe = ent
    nx = ip[I_NX]
    ny = ip[I_NY]
    px = ip[I_PX] != 0
    py = ip[I_PY] != 0
    op = ip[I_OP]
    c = y * nx + x
    k = ns[c]
    rho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8]
    jx = f[1] - f[3] + f[5] - f[6] - f[7] + f[8]
    jy = f[2] - f[4] + f[5] + f[6] - f[7] - f[8]
    gx = par[P_GX]
    gy = par[P_GY]
    o0, o1, o2, o3, o4, o5, o6, o7, o8 = collide(
        f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], gx, gy, par, ip[I_RELAX],
        ip[I_FORCING])
    esum = 0.0
    for s in range(k):
        esum += fracs[sent[c, s]]
    eps = esum if esum < 1.0 else 1.0
    B = weight(eps, tau, ip[I_WMODE])
    keep = 1.0 - B
    out[0] = f[0] + keep * (o0 - f[0])
    out[1] = f[1] + keep * (o1 - f[1])
    out[2] = f[2] + keep * (o2 - f[2])
    out[3] = f[3] + keep * (o3 - f[3])
    out[4] = f[4] + keep * (o4 - f[4])
    out[5] = f[5] + keep * (o5 - f[5])
    out[6] = f[6] + keep * (o6 - f[6])
    out[7] = f[7] + keep * (o7 - f[7])
    out[8] = f[8] + keep * (o8 - f[8])
    xc = x + 0.5
    yc = y + 0.5
    # deep interior: the 3 x 3 block inside one of the cell's particles
    deep = False
    for s in range(k):
        e = sent[c, s]
        if fracs[e] >= FULL:
            p = owner[e]
            dx, dy = offset_min_image(xc, yc, lp[0, p], lp[1, p], nx, ny, px, py)
            ax = abs(dx) + 1.5
            ay = abs(dy) + 1.5
            if ax * ax + ay * ay <= lp[5, p] * lp[5, p]:
                deep = True
    if not deep and op != OP_EQUILIBRIUM_SWAP:
        shift = par[P_SHIFT]
        _feq(rho, (jx + shift * gx) / rho, (jy + shift * gy) / rho, feq)
    omp = par[P_OMEGA_PLUS]
    omm = par[P_OMEGA_MINUS]
    paper = ip[I_FMODE] == FORCE_PAPER
    for s in range(k):
        e = sent[c, s]
        p = owner[e]
        bp = B * fracs[e] / esum
        dx, dy = offset_min_image(xc, yc, lp[0, p], lp[1, p], nx, ny, px, py)
        _feq(rho, lp[2, p] - lp[4, p] * dy, lp[3, p] + lp[4, p] * dx, feqs)
        if deep or op == OP_EQUILIBRIUM_SWAP:
            for q in range(9):
                om[q] = feqs[q] - f[q]
        elif op == OP_NEBB:
            for q in range(9):
                om[q] = f[OPPOSITE[q]] - f[q] + feqs[q] - feq[OPPOSITE[q]]
        else:
            for q in range(9):
                nq = f[q] - feq[q]
                no = f[OPPOSITE[q]] - feq[OPPOSITE[q]]
                om[q] = feqs[q] - f[q] + nq - 0.5 * omp * (nq + no) - 0.5 * omm * (nq - no)
        sx = 0.0
        sy = 0.0
        for q in range(9):
            out[q] += bp * om[q]
            w = om[q]
            if paper and q > 0:
                w *= 1.0 - _covered_by(ns, x + CX[q], y + CY[q], nx, ny, px, py)
            sx += CX[q] * w
            sy += CY[q] * w
        fx = -bp * sx
        fy = -bp * sy
        fe[e, 0] = fx
        fe[e, 1] = fy
        fe[e, 2] = dx * fy - dy * fx
    return B


@njit(cache=True, parallel=True)
def _collide_runs(fl, ns, sent, runs, rowtab, nrows, ent, lp, ip, par, tau, rowB):
    """The runs' cells of :func:`collide_covered`, parallel over rows."""
    nx = ip[I_NX]
    nxa = ip[I_NXA]
    pl = ip[I_NYA] * nxa
    parity = ip[I_PARITY]
    fast = ip[I_FMODE] == FORCE_STANDARD and ip[I_OP] != OP_SUPERPOSITION
    fe = ent[2]
    for r in prange(nrows):
        work = np.empty((5, 9))
        f = work[0]
        out = work[1]
        bsum = 0.0
        # the runs are stored by decreasing column: read them backwards, so a row
        # is walked in memory order
        for t in range(rowtab[r + 1, 0] - 1, rowtab[r, 0] - 1, -1):
            y = runs[t, 0]
            for x in range(runs[t, 1], runs[t, 2] + 1):
                base = y * nxa + x
                # the AA rule of an ordinary cell (never on the border: no wrap);
                # a cell's write slots are its read slots, the opposite direction
                if parity == 0:
                    f0 = fl[base]
                    f1 = fl[pl + base]
                    f2 = fl[2 * pl + base]
                    f3 = fl[3 * pl + base]
                    f4 = fl[4 * pl + base]
                    f5 = fl[5 * pl + base]
                    f6 = fl[6 * pl + base]
                    f7 = fl[7 * pl + base]
                    f8 = fl[8 * pl + base]
                else:
                    f0 = fl[base]
                    f1 = fl[3 * pl + base - 1]
                    f2 = fl[4 * pl + base - nxa]
                    f3 = fl[pl + base + 1]
                    f4 = fl[2 * pl + base + nxa]
                    f5 = fl[7 * pl + base - nxa - 1]
                    f6 = fl[8 * pl + base - nxa + 1]
                    f7 = fl[5 * pl + base + nxa + 1]
                    f8 = fl[6 * pl + base + nxa - 1]
                c = y * nx + x
                if fast and ns[c] == 1:
                    o0, o1, o2, o3, o4, o5, o6, o7, o8, b = _single(
                        f0, f1, f2, f3, f4, f5, f6, f7, f8, sent[c, 0], x, y, ent, lp, ip, par,
                        tau, fe)
                else:
                    f[0] = f0
                    f[1] = f1
                    f[2] = f2
                    f[3] = f3
                    f[4] = f4
                    f[5] = f5
                    f[6] = f6
                    f[7] = f7
                    f[8] = f8
                    b = _cell(work, x, y, ns, sent, ent, lp, ip, par, tau)
                    o0 = out[0]
                    o1 = out[1]
                    o2 = out[2]
                    o3 = out[3]
                    o4 = out[4]
                    o5 = out[5]
                    o6 = out[6]
                    o7 = out[7]
                    o8 = out[8]
                bsum += b
                if parity == 0:
                    fl[base] = o0
                    fl[3 * pl + base] = o1
                    fl[4 * pl + base] = o2
                    fl[pl + base] = o3
                    fl[2 * pl + base] = o4
                    fl[7 * pl + base] = o5
                    fl[8 * pl + base] = o6
                    fl[5 * pl + base] = o7
                    fl[6 * pl + base] = o8
                else:
                    fl[base] = o0
                    fl[pl + base + 1] = o1
                    fl[2 * pl + base + nxa] = o2
                    fl[3 * pl + base - 1] = o3
                    fl[4 * pl + base - nxa] = o4
                    fl[5 * pl + base + nxa + 1] = o5
                    fl[6 * pl + base + nxa - 1] = o6
                    fl[7 * pl + base - nxa - 1] = o7
                    fl[8 * pl + base - nxa + 1] = o8
        rowB[r] = bsum


@njit(cache=True)
def _collide_special(fl, ns, sent, spec_cells, nspec, tables, ent, lp, ip, par, tau, gbuf):
    """The other covered cells of :func:`collide_covered` (serial: a few cells
    along walls and the border); returns their sum of B."""
    kind, rd_t, wr_t, corr_t, zh_type = tables
    nx = ip[I_NX]
    parity = ip[I_PARITY]
    fe = ent[2]
    work = np.empty((5, 9))
    f = work[0]
    out = work[1]
    bsum = 0.0
    for s in range(nspec):
        c = spec_cells[s]
        y = c // nx
        x = c - y * nx
        k = kind[y, x]
        if k < 0:
            # a solid node of the fluid's tables: not updated, no force
            for j in range(ns[c]):
                e = sent[c, j]
                fe[e, 0] = 0.0
                fe[e, 1] = 0.0
                fe[e, 2] = 0.0
            continue
        for q in range(9):
            f[q] = gbuf[s, q]
        bsum += _cell(work, x, y, ns, sent, ent, lp, ip, par, tau)
        rho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8]
        for q in range(9):
            fl[wr_t[parity, k, q]] = out[q] + corr_t[k, q] * rho
    return bsum


@njit(cache=True)
def collide_covered(fl, cover, tables, ent, lp, ip, par, tau, gbuf, rowB):
    """After the fluid step: the IMB collision of every covered cell.

    ``cover = (ns, sent, runs, rowtab, spec, counts)`` of :func:`map_field`;
    the runs' cells (left out of the fluid step) read their populations in
    place by the AA rule for ``ip[I_PARITY]`` and write them back the same
    way; the other covered cells take theirs from ``gbuf``
    (:func:`gather_special`) and write through the fluid's link tables
    ``tables = (kind, rd_t, wr_t, corr_t, zh_type)`` (``f* + corr rho`` on a
    moving-wall link). Parallel over rows. ``rowB`` (rows + 1): per row the
    sum of B, the last element the special cells' (see
    :func:`body_force_weight`)."""
    ns, sent, runs, rowtab, spec, counts = cover
    nrows = counts[C_NROWS]
    _collide_runs(fl, ns, sent, runs, rowtab, nrows, ent, lp, ip, par, tau, rowB)
    rowB[nrows] = _collide_special(fl, ns, sent, spec, counts[C_NSPEC], tables, ent, lp, ip,
                                   par, tau, gbuf)


@njit(cache=True, parallel=True)
def reduce_forces(fe, first, last, lp, F, T):
    """``F[p] = sum of fe[e, :2]``, ``T[p] = sum of fe[e, 2]`` over particle p's
    entries ``first[p] <= e < last[p]``, in entry order (the same sums with
    any number of threads). Entries dropped by :func:`map_field` hold 0."""
    for p in prange(F.shape[0]):
        sx = 0.0
        sy = 0.0
        st = 0.0
        for e in range(first[p], last[p]):
            sx += fe[e, 0]
            sy += fe[e, 1]
            st += fe[e, 2]
        F[p, 0] = sx
        F[p, 1] = sy
        T[p] = st


@njit(cache=True)
def clear_dropped(cells, m, ns, sent, fe):
    """Zero the force of the entries :func:`map_field` dropped (a cell already
    full): every entry not in its cell's slots."""
    for e in range(m):
        c = cells[e]
        held = False
        for s in range(ns[c]):
            if sent[c, s] == e:
                held = True
        if not held:
            fe[e, 0] = 0.0
            fe[e, 1] = 0.0
            fe[e, 2] = 0.0


def body_force_weight(rowB, nrows):
    """``sum_cells B`` of the step (:func:`collide_covered`'s per-row sums, in
    row order, then the special cells')."""
    return float(np.sum(rowB[:nrows])) + float(rowB[nrows])
