"""Prescribed in-band multi-sine motion and its exact steady-state radiation memory force.

The memory force HydroDyn adds to the body loads is F = −μ with μ = K(s) q̇ (the Cummins
convolution). For the velocity q̇_j(t) = Re(V_jk e^{iω_k t}) its steady state is
F_i(t) = −Σ_jk Re(K_ij(jω_k) V_jk e^{iω_k t}) with K(jω) = B(ω) + jω(A(ω) − A∞) taken from
the BEM data themselves at their own frequencies (no fit, no interpolation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class MultiSine:
    omega: np.ndarray  # (n_f,) rad/s, data frequencies
    amp: np.ndarray  # (n_dof, n_f) displacement amplitudes (m or rad)
    phase: np.ndarray  # (n_dof, n_f) rad
    ramp: float  # s: half-cosine ramp on the displacement

    def motion(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, q̈ (n_t, n_dof), the ramp r(t) applied to q exactly (chain rule)."""
        arg = self.omega[None, None, :] * t[:, None, None] + self.phase[None]
        a = self.amp[None]
        w = self.omega[None, None, :]
        s0 = (a * np.sin(arg)).sum(-1)
        s1 = (a * w * np.cos(arg)).sum(-1)
        s2 = (-a * w**2 * np.sin(arg)).sum(-1)
        T = self.ramp
        x = np.clip(t / T, 0.0, 1.0)[:, None]
        inside = ((t > 0) & (t < T))[:, None]
        r0 = 0.5 - 0.5 * np.cos(np.pi * x)
        r1 = np.where(inside, 0.5 * np.pi / T * np.sin(np.pi * x), 0.0)
        r2 = np.where(inside, 0.5 * (np.pi / T) ** 2 * np.cos(np.pi * x), 0.0)
        return r0 * s0, r1 * s0 + r0 * s1, r2 * s0 + 2 * r1 * s1 + r0 * s2

    def memory_force(self, K: np.ndarray, t: np.ndarray, T: np.ndarray | None = None) -> np.ndarray:
        """Steady-state F = −μ (n_t, n_out) for K (n_f, n_out, n_out) at self.omega.

        ``T`` (n_out, n_dof) maps the prescribed velocities onto the DOFs of K (the bodies'
        velocities for a rigid motion of the platform reference point); default identity.
        """
        V = self.amp * self.omega[None, :] * np.exp(1j * self.phase)  # (n_dof, n_f)
        if T is not None:
            V = T @ V
        KV = np.einsum("kij,jk->ik", K, V)  # (n_dof, n_f)
        phasor = np.exp(1j * self.omega[None, None, :] * t[:, None, None])
        return -np.real(KV[None] * phasor).sum(-1)


def data_kernel(ds, omega: np.ndarray) -> np.ndarray:
    """K(jω) = B + jω(A − A∞) of the data set at the given data frequencies."""
    sel = ds.sel(omega=omega)
    A = sel.added_mass.values
    B = sel.radiation_damping.values
    Ainf = ds.added_mass_inf.values
    return B + 1j * omega[:, None, None] * (A - Ainf[None])


def in_band_sine(ds, band: tuple[float, float], n_freq: int, amp_t: float, amp_r: float,
                 ramp: float, seed: int = 0, n_dof: int = 6) -> MultiSine:
    """n_freq data frequencies spread over ``band``, random phases per DOF."""
    w = ds.omega.values
    w = w[np.isfinite(w) & (w >= band[0]) & (w <= band[1])]
    idx = np.unique(np.round(np.linspace(0, w.size - 1, n_freq)).astype(int))
    omega = w[idx]
    n = n_dof
    rng = np.random.default_rng(seed)
    rot = np.array([k % 6 >= 3 for k in range(n)])
    # equal velocity amplitude at every frequency: displacement ∝ 1/ω
    amp = np.where(rot[:, None], amp_r, amp_t) * (omega[0] / omega)[None, :]
    return MultiSine(omega=omega, amp=amp, phase=rng.uniform(0, 2 * np.pi, (n, omega.size)),
                     ramp=ramp)


def rms_error(got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per-column RMS of got − ref relative to the RMS of ref."""
    return np.sqrt(np.mean((got - ref) ** 2, axis=0)) / np.sqrt(np.mean(ref**2, axis=0))


def rigid_transfer(refs) -> np.ndarray:
    """(6·NBody, 6): velocities of body points ``refs`` from the platform's (small motion).

    v_b = v + ω × r_b = v − [r_b]× ω, ω_b = ω.
    """
    blocks = []
    for r in refs:
        x, y, z = r
        skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        blocks.append(np.block([[np.eye(3), -skew], [np.zeros((3, 3)), np.eye(3)]]))
    return np.vstack(blocks)
