"""NumPy twin of the IMB coupling (tests only).

:class:`ReferenceIMB` is the fluid's NumPy reference step
(``lbm_d2q9.reference.ReferenceLBM``: natural layout, two arrays,
``np.roll`` streaming) with its collision replaced by the IMB mixed collision
on the whole grid, written from the equations of ``kernels.py`` with dense
per-particle fraction fields and no cell lists, slots or AA addressing.
Particles with a velocity move by ``x += v`` after each step (prescribed
motion, lattice units).
"""
from __future__ import annotations

import numpy as np

from lbdem.lbm.reference import equilibrium
from lbdem.plugins.fluid.lbm_d2q9.reference import ReferenceLBM
from lbdem.state.lattice import CX, CY, OPPOSITE


def weight_reference(eps, tau, weighting="B2"):
    """Paper eq 19 (B2) or B = eps (B1)."""
    if weighting == "B1":
        return eps
    a = tau - 0.5
    return eps * a / ((1.0 - eps) + a)


def publish_si_reference(F, T, fsi, tsi):
    """NumPy twin of ``kernels.publish_si``: ``(hfx, hfy, htorque, history row)``."""
    return F[:, 0] * fsi, F[:, 1] * fsi, T * tsi, np.concatenate([F.ravel(), T])


class ReferenceIMB(ReferenceLBM):
    """ReferenceLBM with the IMB collision; ``strategy`` is a solid-fraction component."""

    def __init__(self, nx, ny, faces, tau, collision="bgk", forcing="guo", *, particles,
                 strategy, weighting="B2", operator="nebb", force_mode="standard",
                 periodic=(True, True), **kw):
        super().__init__(nx, ny, faces, tau, collision, forcing, **kw)
        self.tau = tau
        self.P = {k: np.array(v, dtype=np.float64) for k, v in particles.items()}
        self.strategy = strategy
        self.weighting, self.operator, self.force_mode = weighting, operator, force_mode
        self.periodic = periodic
        self.force = np.zeros((len(self.P["x"]), 2))
        self.torque = np.zeros(len(self.P["x"]))

    def _fractions(self):
        P = self.P
        return np.array([self.strategy.field([[P["x"][p], P["y"][p]]], [P["r"][p]],
                                             (self.ny, self.nx), self.periodic)
                         for p in range(len(P["x"]))])

    def _rel(self, p):
        """Cell-centre offsets from particle p (minimum image on periodic axes)."""
        yy, xx = np.mgrid[0:self.ny, 0:self.nx]
        dx = xx + 0.5 - self.P["x"][p]
        dy = yy + 0.5 - self.P["y"][p]
        if self.periodic[0]:
            dx = dx - self.nx * np.floor(dx / self.nx + 0.5)
        if self.periodic[1]:
            dy = dy - self.ny * np.floor(dy / self.ny + 0.5)
        return dx, dy

    def _collide(self, G):
        post, rho = super()._collide(G)
        F = G.astype(np.float64)
        rho64 = F.sum(axis=0)
        jx = np.tensordot(CX.astype(float), F, axes=(0, 0))
        jy = np.tensordot(CY.astype(float), F, axes=(0, 0))
        ux = (jx + self.shift * self.fx) / rho64
        uy = (jy + self.shift * self.fy) / rho64
        feq = equilibrium(rho64, ux, uy)
        eps_p = self._fractions()
        S = eps_p.sum(axis=0)
        eps = np.minimum(S, 1.0)
        B = weight_reference(eps, self.tau, self.weighting)
        out = F + (1.0 - B) * (post.astype(np.float64) - F)
        npart = eps_p.shape[0]
        # indicator of the paper's force: the cells with a solid fraction > 0
        inside = S > 0
        rel = [self._rel(p) for p in range(npart)]
        # deep interior: the 3 x 3 neighbourhood inside one of the cell's particles
        deep = np.zeros((self.ny, self.nx), bool)
        for p in range(npart):
            dx, dy = rel[p]
            ax, ay = np.abs(dx) + 1.5, np.abs(dy) + 1.5
            deep |= (eps_p[p] >= 1.0 - 1e-12) & (ax * ax + ay * ay <= self.P["r"][p] ** 2)
        self.deep = deep
        for p in range(npart):
            Bp = np.where(S > 0, B * eps_p[p] / np.where(S > 0, S, 1.0), 0.0)
            dx, dy = rel[p]
            us = self.P["u"][p] - self.P["w"][p] * dy
            vs = self.P["v"][p] + self.P["w"][p] * dx
            feqs = equilibrium(rho64, us, vs)
            if self.operator == "nebb":
                om = F[OPPOSITE] - F + feqs - feq[OPPOSITE]
            elif self.operator == "superposition":
                n = F - feq
                omp, omm = self.omp, self.omm
                om = feqs - F + n - 0.5 * omp * (n + n[OPPOSITE]) - 0.5 * omm * (n - n[OPPOSITE])
            else:
                om = feqs - F
            om = np.where(deep, feqs - F, om)
            out += Bp * om
            fx = np.zeros((self.ny, self.nx))
            fy = np.zeros((self.ny, self.nx))
            for q in range(1, 9):
                keep = np.ones((self.ny, self.nx))
                if self.force_mode == "paper":
                    # neighbour x + e_q: inside a particle, or beyond a wall -> not fluid
                    nb = np.pad(inside, 1, constant_values=True)   # beyond a wall: not fluid
                    if self.periodic[0]:
                        nb[1:-1, 0], nb[1:-1, -1] = inside[:, -1], inside[:, 0]
                    if self.periodic[1]:
                        nb[0, 1:-1], nb[-1, 1:-1] = inside[-1, :], inside[0, :]
                    if all(self.periodic):
                        nb = np.pad(inside, 1, mode="wrap")
                    sh = nb[1 + CY[q]:1 + CY[q] + self.ny, 1 + CX[q]:1 + CX[q] + self.nx]
                    keep = (~sh).astype(float)
                fx += CX[q] * om[q] * keep
                fy += CY[q] * om[q] * keep
            fpx = -Bp * fx
            fpy = -Bp * fy
            self.force[p] = [fpx.sum(), fpy.sum()]
            self.torque[p] = (dx * fpy - dy * fpx).sum()
        self.body_force_weight = float((1.0 - B).sum())
        return out.astype(self.dtype), rho

    def step(self, n=1):
        for _ in range(n):
            self._step()
            self.P["x"] += self.P["u"]
            self.P["y"] += self.P["v"]
            if self.periodic[0]:
                self.P["x"] %= self.nx
            if self.periodic[1]:
                self.P["y"] %= self.ny

