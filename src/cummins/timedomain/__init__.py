"""The Cummins equation (4) in time: state-space model, exact simulation, direct convolution.

(M + A∞) ξ̈ + ∫_0^t K(t − t') ξ̇(t') dt' + B_e ξ̇ + (G + G_e) ξ = τ_exc        (4)

- :mod:`~cummins.timedomain.assemble`: :func:`cummins_model` gathers M, A∞, G, the MIMO
  radiation model K̂ and optional extra linear damping B_e and stiffness G_e into a
  :class:`~cummins.models.CumminsModel`; :func:`cummins_state_space` writes it as one LTI
  system, states [ξ, ξ̇, x_rad], input τ_exc, outputs [ξ; ξ̇].
- :mod:`~cummins.timedomain.integrate`: :func:`simulate` integrates it exactly (matrix
  exponential, zero- or first-order hold); :func:`free_decay`, :func:`mechanical_energy`,
  :func:`drift`.
- :mod:`~cummins.timedomain.convolution`: :func:`simulate_convolution` is the reference, (4)
  with K(t) from the data by eq. (9), the convolution evaluated directly at every step.
- :mod:`~cummins.timedomain.waves`: :func:`wave_excitation` builds τ_exc(t) from the
  excitation force of the data and a wave spectrum (JONSWAP, Pierson–Moskowitz) or a regular
  wave.
- :mod:`~cummins.timedomain.motions`: :func:`write_motions`.

Results are :class:`xarray.Dataset` over ``time`` and ``dof`` with variables
``displacement`` [m | rad], ``velocity`` [m/s | rad/s] and ``force`` [N | N m].
"""

from __future__ import annotations

from ._common import DIM_DOF
from .assemble import cummins_model, cummins_state_space
from .convolution import KERNEL_TOLERANCE, simulate_convolution
from .integrate import (
    BLOCK_STEPS,
    DRIFT_BOUND,
    FREE_RATIO,
    discretize,
    drift,
    free_decay,
    mechanical_energy,
    simulate,
)
from .motions import write_motions
from .waves import wave_excitation, wave_spectrum

__all__ = [
    "cummins_model",
    "cummins_state_space",
    "discretize",
    "simulate",
    "free_decay",
    "simulate_convolution",
    "wave_excitation",
    "wave_spectrum",
    "mechanical_energy",
    "drift",
    "write_motions",
    "DIM_DOF",
    "BLOCK_STEPS",
    "KERNEL_TOLERANCE",
    "DRIFT_BOUND",
    "FREE_RATIO",
]
