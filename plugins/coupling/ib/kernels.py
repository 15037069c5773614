"""IB kernels (numba): markers, delta stencils, moments, direct forcing, spreading.

Immersed boundary with direct forcing (Peskin 2002; Feng & Michaelides
2004; Uhlmann 2005; multi-direct forcing: Luo et al. 2007, Breugem 2012),
spread through the fluid's Guo forcing (per-cell force field).

Markers: ``N = max(8, ceil(2 pi R / h))`` points on each circle (h the
marker spacing, ~1 dx), at angles ``theta_p + 2 pi k / N``, each carrying
the area ``dV = 2 pi R / N`` (arc length times one cell). Desired velocity
``U_k = U_p + W_p x (X_k - X_p)``.

Discrete delta ``delta(x) = phi(x) phi(y)`` on the nodes (cell centres
``i + 1/2``), with phi one of

* ``peskin2``: ``1 - |r|`` for ``|r| <= 1`` (linear hat, 2 points),
* ``peskin3`` (Roma, Peskin & Berger 1999): ``(1 + sqrt(1 - 3 r^2)) / 3`` for
  ``|r| <= 1/2``, ``(5 - 3|r| - sqrt(1 - 3 (1 - |r|)^2)) / 6`` for
  ``1/2 <= |r| <= 3/2``,
* ``peskin4`` (Peskin 2002): ``(3 - 2|r| + sqrt(1 + 4|r| - 4 r^2)) / 8`` for
  ``|r| <= 1``, ``(5 - 2|r| - sqrt(-7 + 12|r| - 4 r^2)) / 8`` for
  ``1 <= |r| <= 2``;

each sums to one over the nodes (periodic axes wrap; beyond a wall the
stencil is cut, and the force spread is then the part that lands in the
domain: the particle's reaction is computed from what was spread, so the
momentum balance stays exact).

Direct forcing, per step, from the pre-collision moments ``rho, j`` of the
support nodes: the velocity without the IB force is ``u* = (j + g/2)/rho``
(g the uniform body force, Guo's half-force shift); with the node force
field ``f`` it is ``u = u* + f / (2 rho)``. Iteration ``m = 1..M`` (M = 1:
plain direct forcing): interpolate ``u(X_k) = sum delta u``, add
``F_k += 2 rho_k (U_k - u(X_k))`` (``rho_k`` the interpolated density), spread
``f = sum_k F_k delta dV_k``. The no-slip error reported is
``max_k |U_k - u(X_k)|`` after the last iteration, with ``u`` including the
final force (what the fluid step will see at the markers).

Spreading. ``force_field``: the node forces go into the fluid component's
per-cell force field (its force-field kernel variant, over the whole grid).
``override`` (default): the support nodes are gathered before the fluid step
and, after it, recomputed with the Guo-forced collision of ``g + f`` and
written over the fluid's result, so the fluid keeps its plain kernel and the
cost scales with the support, not the grid. Both give the same populations.

Hydrodynamic force on particle p: ``-sum_nodes f`` of its markers, torque
``-sum_k (X_k - X_p) x F_k dV_k``; plus, with ``internal_mass: rigid_body``
(Uhlmann 2005), the rate of change of the momentum of the fluid inside the
particle taken as a rigid body: ``rho_f V_p dU_p/dt`` and
``rho_f (pi R^4 / 2) dW_p/dt`` (per depth; lagged by one step).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from lbdem.plugins.coupling.common import lattice_into, publish_si
from lbdem.plugins.fluid.lbm_d2q9.kernels import _collide
from lbdem.plugins.fluid.lbm_d2q9.slots import (STATUS_OK, STATUS_SOLID, STATUS_ZOU_HE,
                                                bulk_slot, slot_of)
from lbdem.state.lattice import CX, CY

KERNELS = {"peskin2": 2, "peskin3": 3, "peskin4": 4}
ERR_ZOU_HE = -1


@njit(cache=True)
def phi(r, width):
    """1D discrete delta of support ``width`` (2, 3 or 4 points)."""
    a = abs(r)
    if width == 2:
        return 1.0 - a if a < 1.0 else 0.0
    if width == 3:
        if a <= 0.5:
            return (1.0 + math.sqrt(1.0 - 3.0 * a * a)) / 3.0
        if a <= 1.5:
            b = 1.0 - a
            return (5.0 - 3.0 * a - math.sqrt(max(1.0 - 3.0 * b * b, 0.0))) / 6.0
        return 0.0
    if a <= 1.0:
        return (3.0 - 2.0 * a + math.sqrt(1.0 + 4.0 * a - 4.0 * a * a)) / 8.0
    if a <= 2.0:
        return (5.0 - 2.0 * a - math.sqrt(max(-7.0 + 12.0 * a - 4.0 * a * a, 0.0))) / 8.0
    return 0.0


@njit(cache=True)
def stencils(mx, my, nm, width, nx, ny, px, py, mark, unodes, st_node, st_w):
    """For each marker, its ``width^2`` stencil: ``st_node[k, s]`` (index into
    the distinct support nodes ``unodes``, -1 where cut by a wall) and weight
    ``st_w[k, s]``. ``mark`` (int32 per grid cell, -1) is left so. Returns the
    number of distinct nodes."""
    nu = 0
    wxs = np.empty(width)
    for k in range(nm):
        x = mx[k]
        y = my[k]
        i0 = int(math.floor(x - 0.5 - 0.5 * width)) + 1
        j0 = int(math.floor(y - 0.5 - 0.5 * width)) + 1
        for ii in range(width):        # the x weights, once per marker
            wxs[ii] = phi(i0 + ii + 0.5 - x, width)
        s = 0
        for jj in range(width):
            j = j0 + jj
            wy = phi(j + 0.5 - y, width)
            jw = j
            if jw < 0 or jw >= ny:
                if py:
                    jw = jw % ny
                else:
                    jw = -1
            for ii in range(width):
                i = i0 + ii
                wx = wxs[ii]
                iw = i
                if iw < 0 or iw >= nx:
                    if px:
                        iw = iw % nx
                    else:
                        iw = -1
                if iw < 0 or jw < 0:
                    st_node[k, s] = -1
                    st_w[k, s] = 0.0
                else:
                    c = jw * nx + iw
                    u = mark[c]
                    if u < 0:
                        u = nu
                        mark[c] = u
                        unodes[u] = c
                        nu += 1
                    st_node[k, s] = u
                    st_w[k, s] = wx * wy
                s += 1
    for u in range(nu):
        mark[unodes[u]] = -1
    return nu


@njit(cache=True)
def gather_moments(fl, parity, unodes, nu, nx, ny, nya, nxa, kind, rd_t, wr_t, zh_type,
                   rho, jx, jy):
    """Pre-collision density and momentum of the support nodes (parity
    ``parity``). Returns 0, or ``ERR_ZOU_HE - u`` for a Zou-He node."""
    for u in range(nu):
        c = unodes[u]
        y = c // nx
        x = c - y * nx
        k = kind[y, x]
        if k >= 0 and zh_type[k] != 0:
            return ERR_ZOU_HE - u
        if k == -2:
            rho[u] = 1.0
            jx[u] = 0.0
            jy[u] = 0.0
            continue
        r = 0.0
        a = 0.0
        b = 0.0
        for q in range(9):
            v = fl[slot_of(q, y, x, parity, True, nx, ny, nya, nxa, kind, rd_t, wr_t)]
            r += v
            a += CX[q] * v
            b += CY[q] * v
        rho[u] = r
        jx[u] = a
        jy[u] = b
    return 0


#: node status of the override path: ``slots.STATUS_*`` (0 ok: slots stored, 1 Zou-He,
#: 2 solid) or an ordinary bulk cell, whose slots follow the AA rule (not stored)
NODE_ORDINARY = 3


@njit(cache=True)
def gather_support(fl, parity, unodes, nu, nx, ny, nya, nxa, kind, rd_t, wr_t, corr_t, zh_type,
                   wr, corr, status, buf, rho, jx, jy):
    """``spreading: override``: the pre-collision populations of the support nodes
    for ``parity`` in ``buf`` and their moments; ``status`` per node
    (``NODE_ORDINARY`` for a bulk cell, whose slots :func:`collide_support`
    computes by the AA rule again; else ``slots.STATUS_*``, with the write slots and
    wall terms of the fluid's tables in ``wr, corr``). The slots are those of
    ``slots.cell_slots``, written out here so that the nodes' read slots are not
    stored. Returns 0, or ``ERR_ZOU_HE - u`` for a Zou-He node."""
    for u in range(nu):
        c = unodes[u]
        y = c // nx
        x = c - y * nx
        kk = kind[y, x]
        if kk == -2:
            status[u] = STATUS_SOLID
            rho[u] = 1.0
            jx[u] = 0.0
            jy[u] = 0.0
            continue
        r = 0.0
        a = 0.0
        b = 0.0
        if kk >= 0:
            if zh_type[kk] != 0:
                status[u] = STATUS_ZOU_HE
                return ERR_ZOU_HE - u
            status[u] = STATUS_OK
            for q in range(9):
                wr[u, q] = wr_t[parity, kk, q]
                corr[u, q] = corr_t[kk, q]
                v = fl[rd_t[parity, kk, q]]
                buf[u, q] = v
                r += v
                a += CX[q] * v
                b += CY[q] * v
        else:
            status[u] = NODE_ORDINARY
            for q in range(9):
                v = fl[bulk_slot(q, y, x, parity, True, nx, ny, nya, nxa)]
                buf[u, q] = v
                r += v
                a += CX[q] * v
                b += CY[q] * v
        rho[u] = r
        jx[u] = a
        jy[u] = b
    return 0


@njit(cache=True)
def collide_support(fl, buf, wr, corr, status, nu, unodes, parity, nx, ny, nya, nxa, fxn, fyn,
                    par, relax):
    """``spreading: override``: the Guo-forced collision of the support nodes
    with the total force ``g + f_IB`` (``par`` built for Guo forcing), written to
    their write slots (stored by :func:`gather_support`, or by the AA rule for
    ordinary cells): what the fluid's force-field kernel computes there."""
    gx = par[4]
    gy = par[5]
    for u in range(nu):
        st = status[u]
        if st != STATUS_OK and st != NODE_ORDINARY:
            continue
        rho = 0.0
        for q in range(9):
            rho += buf[u, q]
        o = _collide(buf[u, 0], buf[u, 1], buf[u, 2], buf[u, 3], buf[u, 4], buf[u, 5],
                     buf[u, 6], buf[u, 7], buf[u, 8], gx + fxn[u], gy + fyn[u], par, relax, 2)
        if st == STATUS_OK:
            for q in range(9):
                fl[wr[u, q]] = o[q] + corr[u, q] * rho
            continue
        c = unodes[u]
        y = c // nx
        x = c - y * nx
        for q in range(9):
            fl[bulk_slot(q, y, x, parity, False, nx, ny, nya, nxa)] = o[q]


@njit(cache=True)
def direct_forcing(st_node, st_w, nm, S, nu, rho, jx, jy, gx, gy, shift, ud, vd, dv, iters,
                   fxn, fyn, Fx, Fy):
    """Multi-direct forcing; fills the node forces ``fxn, fyn`` (nu) and the
    marker force densities ``Fx, Fy`` (nm). Returns (no-slip error after the
    last iteration, slip before forcing), both max over markers."""
    for u in range(nu):
        fxn[u] = 0.0
        fyn[u] = 0.0
    for k in range(nm):
        Fx[k] = 0.0
        Fy[k] = 0.0
    slip0 = 0.0
    err = 0.0
    for it in range(iters + 1):
        err = 0.0
        for k in range(nm):
            ui = 0.0
            vi = 0.0
            ri = 0.0
            for s in range(S):
                u = st_node[k, s]
                if u < 0:
                    continue
                w = st_w[k, s]
                r = rho[u]
                ui += w * (jx[u] + shift * gx + 0.5 * fxn[u]) / r
                vi += w * (jy[u] + shift * gy + 0.5 * fyn[u]) / r
                ri += w * r
            ex = ud[k] - ui
            ey = vd[k] - vi
            e = math.sqrt(ex * ex + ey * ey)
            if e > err:
                err = e
            if it < iters:
                Fx[k] += 2.0 * ri * ex
                Fy[k] += 2.0 * ri * ey
        if it == 0:
            slip0 = err
        if it == iters:
            break
        for u in range(nu):
            fxn[u] = 0.0
            fyn[u] = 0.0
        for k in range(nm):
            a = Fx[k] * dv[k]
            b = Fy[k] * dv[k]
            for s in range(S):
                u = st_node[k, s]
                if u >= 0:
                    fxn[u] += st_w[k, s] * a
                    fyn[u] += st_w[k, s] * b
    return err, slip0


@njit(cache=True)
def reactions(st_node, st_w, nm, S, mp, mx, my, X, Y, Fx, Fy, dv, nx, ny, px, py, F, T):
    """Force and torque of the IB forcing on each particle: minus what its
    markers spread (and the lever arms of its markers)."""
    for k in range(nm):
        p = mp[k]
        a = Fx[k] * dv[k]
        b = Fy[k] * dv[k]
        tot = 0.0
        for s in range(S):
            if st_node[k, s] >= 0:
                tot += st_w[k, s]
        F[p, 0] -= a * tot
        F[p, 1] -= b * tot
        dx = mx[k] - X[p]
        dy = my[k] - Y[p]
        if px:
            dx -= nx * math.floor(dx / nx + 0.5)
        if py:
            dy -= ny * math.floor(dy / ny + 0.5)
        T[p] -= (dx * b - dy * a) * tot


@njit(cache=True)
def set_field(field, unodes, nu, fxn, fyn, nx):
    for u in range(nu):
        c = unodes[u]
        y = c // nx
        x = c - y * nx
        field[0, y, x] = fxn[u]
        field[1, y, x] = fyn[u]


@njit(cache=True)
def clear_field(field, unodes, nu, nx):
    for u in range(nu):
        c = unodes[u]
        y = c // nx
        x = c - y * nx
        field[0, y, x] = 0.0
        field[1, y, x] = 0.0


@njit(cache=True, inline="always")
def _markers_on(r, spacing):
    """Markers on a circle of radius ``r``: max(8, ceil(2 pi r / spacing))."""
    return max(8, int(math.ceil(2.0 * math.pi * r / spacing)))


@njit(cache=True, nogil=True)
def marker_count(R, spacing):
    """Markers of all circles."""
    total = 0
    for p in range(R.size):
        total += _markers_on(R[p], spacing)
    return total


@njit(cache=True, nogil=True)
def markers_into(X, Y, TH, R, U, V, W, spacing, mx, my, ud, vd, dv, mp):
    """Marker positions, desired velocities (rigid motion), areas and owners into the
    given arrays: :func:`_markers_on` markers evenly on each circle of radius R from
    angle TH (Uhlmann 2005's Lagrangian points; NumPy twin:
    reference.markers_reference). Returns the number of markers, or minus it when the
    arrays are too short (nothing written)."""
    total = marker_count(R, spacing)
    if total > mx.shape[0]:
        return -total
    m = 0
    for p in range(X.size):
        cp = _markers_on(R[p], spacing)
        r = R[p]
        area = 2.0 * math.pi * r / cp
        for k in range(cp):
            ang = TH[p] + 2.0 * math.pi * k / cp
            c = math.cos(ang)
            s = math.sin(ang)
            mx[m] = X[p] + r * c
            my[m] = Y[p] + r * s
            ud[m] = U[p] - W[p] * r * s
            vd[m] = V[p] + W[p] * r * c
            dv[m] = area
            mp[m] = p
            m += 1
    return total


# ---------------------------------------------------------------------------------------
# ``spreading: override`` in one call per phase (the component's path): the kernels
# above, in order
@njit(cache=True)
def geometry_override(fl, parity, nx, ny, nya, nxa, kind, rd_t, wr_t, corr_t, zh_type, px,
                      py, x, y, theta, vx, vy, omega, radius, inv_dx, k, dt, lp, remark,
                      retraction, spacing, width, mk, mp, nm, mark, unodes, nu, st_node, st_w,
                      wr, corr, status, buf, node, marker, iters, gx, gy, shift, rigid,
                      uprev, F, T, slip):
    """The geometry phase of ``spreading: override``: the lattice state
    ``lp[0:6] = (x, y) / dx, (vx, vy) dt / dx, omega dt, radius / dx``
    (``CouplingBase.lattice_particles``); with ``remark`` the markers on the circles
    of radius ``max(R - retraction, 1/2)`` (:func:`markers_into` into the rows of
    ``mk``: x, y, u, v, dV; owners ``mp``) and their stencils (:func:`stencils`),
    else the ``nm`` markers and ``nu`` support nodes already there (fixed
    particles); :func:`gather_support` into ``buf`` and the rows rho, jx, jy of
    ``node``; :func:`direct_forcing` (node forces in the rows fx, fy of ``node``,
    marker forces in the rows of ``marker``; ``slip`` = no-slip error after it,
    slip before it); the reactions on F, T (zeroed first) and, with ``rigid``, the
    internal-mass terms against the previous velocities ``uprev`` (updated).

    Returns (markers, support nodes, code): code 0, ``ERR_ZOU_HE - u`` for a
    Zou-He support node, or 1 when the marker arrays are too short (markers is
    then minus the count needed; nothing else done)."""
    n = x.shape[0]
    lattice_into(x, y, vx, vy, omega, radius, inv_dx, k, dt, lp)
    X = lp[0]
    Y = lp[1]
    U = lp[2]
    V = lp[3]
    W = lp[4]
    R = lp[5]
    if remark:
        rm = np.empty(n)
        for i in range(n):
            rm[i] = max(R[i] - retraction, 0.5)
        nm = markers_into(X, Y, theta, rm, U, V, W, spacing, mk[0], mk[1], mk[2], mk[3],
                          mk[4], mp)
        if nm < 0:
            return nm, 0, 1
        nu = stencils(mk[0], mk[1], nm, width, nx, ny, px, py, mark, unodes, st_node, st_w)
    res = gather_support(fl, parity, unodes, nu, nx, ny, nya, nxa, kind, rd_t, wr_t, corr_t,
                         zh_type, wr, corr, status, buf, node[0], node[1], node[2])
    if res < 0:
        return nm, nu, res
    S = width * width
    err, slip0 = direct_forcing(st_node, st_w, nm, S, nu, node[0], node[1], node[2], gx, gy,
                                shift, mk[2], mk[3], mk[4], iters, node[3], node[4], marker[0],
                                marker[1])
    slip[0] = err
    slip[1] = slip0
    for i in range(n):
        F[i, 0] = 0.0
        F[i, 1] = 0.0
        T[i] = 0.0
    reactions(st_node, st_w, nm, S, mp, mk[0], mk[1], X, Y, marker[0], marker[1], mk[4], nx,
              ny, px, py, F, T)
    if rigid:
        for i in range(n):
            area = math.pi * R[i] * R[i]
            F[i, 0] += area * (U[i] - uprev[0, i])
            F[i, 1] += area * (V[i] - uprev[1, i])
            T[i] += 0.5 * area * R[i] * R[i] * (W[i] - uprev[2, i])
    for i in range(n):
        uprev[0, i] = U[i]
        uprev[1, i] = V[i]
        uprev[2, i] = W[i]
    return nm, nu, 0


@njit(cache=True)
def post_override(fl, buf, wr, corr, status, nu, unodes, parity, nx, ny, nya, nxa, node, par,
                  relax, F, T, fsi, tsi, hfx, hfy, htorque, hist_row):
    """The post phase of ``spreading: override``: :func:`collide_support` with the
    node forces of :func:`geometry_override`, and the forces in SI with the history
    row (``common.publish_si``)."""
    collide_support(fl, buf, wr, corr, status, nu, unodes, parity, nx, ny, nya, nxa, node[3],
                    node[4], par, relax)
    publish_si(F, T, fsi, tsi, hfx, hfy, htorque, hist_row)
