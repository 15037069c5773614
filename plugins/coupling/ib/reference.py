"""NumPy twin of the IB coupling (tests only).

:class:`ReferenceIB` computes, every step, the direct-forcing field on the
whole grid from the natural populations with a dense interpolation matrix
(markers x nodes) built from the delta formulas, hands it to the fluid's
NumPy reference step as its force field, and records the reaction on the
particles; no stencils, slots or AA addressing. Prescribed particles move
by their velocity after each step (lattice units).
"""
from __future__ import annotations

import numpy as np

from lbdem.lbm.reference import moments
from lbdem.plugins.fluid.lbm_d2q9.reference import ReferenceLBM


def markers_reference(X, Y, TH, R, U, V, W, spacing):
    """NumPy twin of kernels.markers_into: marker positions, desired velocities, areas and
    owners, max(8, ceil(2 pi R / spacing)) markers per circle."""
    counts = np.maximum(8, np.ceil(2.0 * np.pi * R / spacing)).astype(np.int64)
    mp = np.repeat(np.arange(X.size, dtype=np.int64), counts)
    start = np.concatenate([[0], np.cumsum(counts)])
    k = np.arange(mp.size) - start[mp]
    ang = TH[mp] + 2.0 * np.pi * k / counts[mp]
    c, s = np.cos(ang), np.sin(ang)
    r = R[mp]
    return (X[mp] + r * c, Y[mp] + r * s, U[mp] - W[mp] * r * s, V[mp] + W[mp] * r * c,
            2.0 * np.pi * r / counts[mp], mp)


def support_reference(mx, my, width, nx, ny, px, py):
    """NumPy twin of the support of the markers (kernels.build_nodes and the weights
    of kernels.band_nodes): each marker's ``width^2`` stencil points, row by row
    from ``(i0, j0) = floor((x, y) - 1/2 - width/2) + 1``, as flat cells ``(nm,
    width^2)`` (-1 where a wall cuts one; wrapped on periodic axes) with their
    weights ``phi_x phi_y``; the support nodes (the distinct cells, sorted); the
    sum of each marker's weights inside the domain."""
    kernel = {2: "peskin2", 3: "peskin3", 4: "peskin4"}[width]
    i0 = np.floor(mx - 0.5 - 0.5 * width).astype(np.int64) + 1
    j0 = np.floor(my - 0.5 - 0.5 * width).astype(np.int64) + 1
    off = np.arange(width)
    ii = i0[:, None] + off[None, :]
    jj = j0[:, None] + off[None, :]
    wx = phi_reference(ii + 0.5 - mx[:, None], kernel)
    wy = phi_reference(jj + 0.5 - my[:, None], kernel)
    iw = ii % nx if px else np.where((ii >= 0) & (ii < nx), ii, -1)
    jw = jj % ny if py else np.where((jj >= 0) & (jj < ny), jj, -1)
    cut = (jw[:, :, None] < 0) | (iw[:, None, :] < 0)
    cells = np.where(cut, -1, jw[:, :, None] * nx + iw[:, None, :]).reshape(mx.size, -1)
    w = (wy[:, :, None] * wx[:, None, :]).reshape(mx.size, -1)
    tot = np.where(cells >= 0, w, 0.0).sum(axis=1)
    return cells, w, np.unique(cells[cells >= 0]), tot


def spread_reference(cells, w, a, b, nodes):
    """NumPy twin of kernels.spread: ``f_node = sum_k sum_s w[k, s] (a_k, b_k)`` on
    the support nodes ``nodes`` (sorted cells) from the stencils of
    :func:`support_reference`, accumulated in the order of the serial scatter
    (``np.add.at``: marker by marker, stencil point by stencil point)."""
    idx = np.searchsorted(nodes, cells)
    ok = cells >= 0
    fx = np.zeros(nodes.size)
    fy = np.zeros(nodes.size)
    np.add.at(fx, idx[ok], (w * a[:, None])[ok])
    np.add.at(fy, idx[ok], (w * b[:, None])[ok])
    return fx, fy


def phi_reference(r, kernel):
    a = np.abs(np.asarray(r, dtype=np.float64))
    if kernel == "peskin2":
        return np.where(a < 1, 1 - a, 0.0)
    if kernel == "peskin3":
        inner = (1 + np.sqrt(np.clip(1 - 3 * a * a, 0, None))) / 3
        b = 1 - a
        outer = (5 - 3 * a - np.sqrt(np.clip(1 - 3 * b * b, 0, None))) / 6
        return np.where(a <= 0.5, inner, np.where(a <= 1.5, outer, 0.0))
    inner = (3 - 2 * a + np.sqrt(np.clip(1 + 4 * a - 4 * a * a, 0, None))) / 8
    outer = (5 - 2 * a - np.sqrt(np.clip(-7 + 12 * a - 4 * a * a, 0, None))) / 8
    return np.where(a <= 1, inner, np.where(a <= 2, outer, 0.0))


class ReferenceIB(ReferenceLBM):
    def __init__(self, nx, ny, faces, tau, collision="bgk", *, particles, kernel="peskin3",
                 iterations=1, spacing=1.0, retraction=0.3, internal_mass="rigid_body",
                 periodic=(True, True),
                 force=(0.0, 0.0), **kw):
        super().__init__(nx, ny, faces, tau, collision, "guo", force=force, **kw)
        self.g = np.array(force, dtype=np.float64)
        self.P = {k: np.array(v, dtype=np.float64) for k, v in particles.items()}
        self.kernel, self.iterations, self.spacing = kernel, iterations, spacing
        self.internal_mass = internal_mass
        self.retraction = retraction
        self.periodic = periodic
        self.uprev = (self.P["u"].copy(), self.P["v"].copy(), self.P["w"].copy())

    def _delta_matrix(self, mx, my):
        """D[k, node]: delta weights of marker k on every node (wrapped / cut)."""
        ny, nx = self.ny, self.nx
        xs = np.arange(nx) + 0.5
        ys = np.arange(ny) + 0.5
        dx = xs[None, :] - mx[:, None]
        dy = ys[None, :] - my[:, None]
        wx = phi_reference(dx, self.kernel)
        wy = phi_reference(dy, self.kernel)
        if self.periodic[0]:
            wx = wx + phi_reference(dx - nx, self.kernel) + phi_reference(dx + nx, self.kernel)
        if self.periodic[1]:
            wy = wy + phi_reference(dy - ny, self.kernel) + phi_reference(dy + ny, self.kernel)
        return (wy[:, :, None] * wx[:, None, :]).reshape(mx.size, ny * nx)

    def step(self, n=1):
        for _ in range(n):
            self._ib_step()

    def _ib_step(self):
        P = self.P
        npart = P["x"].size
        rm = np.maximum(P["r"] - self.retraction, 0.5)        # marker radius
        counts = np.maximum(8, np.ceil(2 * np.pi * rm / self.spacing)).astype(int)
        mx, my, ud, vd, dv, mp = [], [], [], [], [], []
        for p in range(npart):
            ang = P["th"][p] + 2 * np.pi * np.arange(counts[p]) / counts[p]
            r = rm[p]
            mx.append(P["x"][p] + r * np.cos(ang))
            my.append(P["y"][p] + r * np.sin(ang))
            ud.append(P["u"][p] - P["w"][p] * r * np.sin(ang))
            vd.append(P["v"][p] + P["w"][p] * r * np.cos(ang))
            dv.append(np.full(counts[p], 2 * np.pi * r / counts[p]))
            mp.append(np.full(counts[p], p))
        mx, my, ud, vd, dv, mp = map(np.concatenate, (mx, my, ud, vd, dv, mp))
        D = self._delta_matrix(mx, my)
        G = self.populations().astype(np.float64)
        rho, _, _ = moments(G, 0.0, 0.0, 0.0)
        jx = np.tensordot(np.array([0, 1, 0, -1, 0, 1, -1, -1, 1], float), G, axes=(0, 0))
        jy = np.tensordot(np.array([0, 0, 1, 0, -1, 1, 1, -1, -1], float), G, axes=(0, 0))
        rho, jx, jy = rho.ravel(), jx.ravel(), jy.ravel()
        Fx = np.zeros(mx.size)
        Fy = np.zeros(mx.size)
        fx = np.zeros(rho.size)
        fy = np.zeros(rho.size)
        rk = D @ rho
        for it in range(self.iterations + 1):
            ui = D @ ((jx + 0.5 * self.g[0] + 0.5 * fx) / rho)
            vi = D @ ((jy + 0.5 * self.g[1] + 0.5 * fy) / rho)
            err = np.hypot(ud - ui, vd - vi).max()
            if it == 0:
                self.slip0 = err
            if it == self.iterations:
                break
            Fx += 2 * rk * (ud - ui)
            Fy += 2 * rk * (vd - vi)
            fx = D.T @ (Fx * dv)
            fy = D.T @ (Fy * dv)
        self.noslip_error = err
        ny, nx = self.ny, self.nx
        self.fx = (self.g[0] + fx.reshape(ny, nx)).astype(self.dtype)
        self.fy = (self.g[1] + fy.reshape(ny, nx)).astype(self.dtype)
        tot = D.sum(axis=1)
        self.force = np.zeros((npart, 2))
        self.torque = np.zeros(npart)
        for p in range(npart):
            m = mp == p
            a, b = Fx[m] * dv[m] * tot[m], Fy[m] * dv[m] * tot[m]
            self.force[p] = [-a.sum(), -b.sum()]
            ddx = mx[m] - P["x"][p]
            ddy = my[m] - P["y"][p]
            if self.periodic[0]:
                ddx -= nx * np.floor(ddx / nx + 0.5)
            if self.periodic[1]:
                ddy -= ny * np.floor(ddy / ny + 0.5)
            self.torque[p] = -(ddx * b - ddy * a).sum()
        if self.internal_mass == "rigid_body":
            area = np.pi * P["r"] ** 2
            self.force[:, 0] += area * (P["u"] - self.uprev[0])
            self.force[:, 1] += area * (P["v"] - self.uprev[1])
            self.torque += 0.5 * area * P["r"] ** 2 * (P["w"] - self.uprev[2])
        self.uprev = (P["u"].copy(), P["v"].copy(), P["w"].copy())
        self._step()
        P["x"] += P["u"]
        P["y"] += P["v"]
        P["th"] += P["w"]
        if self.periodic[0]:
            P["x"] %= nx
        if self.periodic[1]:
            P["y"] %= ny
