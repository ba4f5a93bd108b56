"""MIMO assembly (20): a state space built from known SISO parts has exactly their transfer
matrix."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cummins.errors import ModelError
from cummins.models import CouplingFit, RadiationFit
from cummins.realize import radiation_model, realize

DOFS = ("Surge", "Heave", "Pitch")


def coupling(i, j, num, den):
    A, B, C, D = realize(num, den)
    return CouplingFit(
        influenced_dof=i, radiating_dof=j, order=len(den) - 1, num=np.asarray(num, float),
        den=np.asarray(den, float), A=A, B=B, C=C, D=D, stable=True, passive=None, metrics={},
        band=(0.1, 2.0), omega=np.linspace(0.1, 2.0, 5),
    )


def tf(num, den, w):
    s = 1j * w
    return np.polyval(num, s) / np.polyval(den, s)


def poly_from_poles(poles):
    return np.real(np.poly(poles))


PARTS = {
    ("Surge", "Surge"): ([3.0, 1.0, 0.0], poly_from_poles([-0.3 + 0.8j, -0.3 - 0.8j, -1.5])),
    ("Surge", "Pitch"): ([-2.0, 0.0], poly_from_poles([-0.5 + 0.4j, -0.5 - 0.4j])),
    ("Heave", "Heave"): (
        [5.0, 0.5, 2.0, 0.0],
        poly_from_poles([-0.2 + 1j, -0.2 - 1j, -0.7 + 0.3j, -0.7 - 0.3j]),
    ),
    ("Pitch", "Pitch"): ([1.0, 0.0], poly_from_poles([-0.4 + 0.6j, -0.4 - 0.6j])),
}
W = np.logspace(-3, 2, 400)
REL = 1e-10  # realisation is exact; only rounding of the modal form remains


def expected(parts, symmetric):
    n = len(DOFS)
    H = np.zeros((W.size, n, n), complex)
    for (i, j), (num, den) in parts.items():
        a, b = DOFS.index(i), DOFS.index(j)
        H[:, a, b] = tf(num, den, W)
        if symmetric:
            H[:, b, a] = tf(num, den, W)
    return H


def test_symmetric_fit_gives_the_transfer_matrix_of_its_parts():
    fits = {k: coupling(*k, *v) for k, v in PARTS.items()}
    rm = radiation_model(RadiationFit(couplings=fits, dofs=DOFS, added_mass_inf=np.eye(3)))
    H = rm.frequency_response(W)
    E = expected(PARTS, symmetric=True)
    assert np.abs(H - E).max() <= REL * np.abs(E).max()
    # Surge-Pitch realised once per column it feeds: twice (driven by Pitch and by Surge velocity)
    assert rm.n_states == 3 + 2 + 4 + 2 + 2 == rm.info["n_states"]
    assert rm.info["states_per_dof"] == [3 + 2, 4, 2 + 2]


def test_states_are_contiguous_blocks_per_radiating_dof_in_dof_order():
    fits = {k: coupling(*k, *v) for k, v in PARTS.items()}
    rm = radiation_model(RadiationFit(couplings=fits, dofs=DOFS, added_mass_inf=np.eye(3)))
    assert np.all(np.diff(rm.state_dof) >= 0)
    for (i, j), (s0, s1) in rm.blocks.items():
        assert np.all(rm.state_dof[s0:s1] == DOFS.index(j))
        # the block is driven by ξ̇_j only and feeds μ_i only
        assert np.count_nonzero(rm.B[s0:s1][:, [k for k in range(3) if k != DOFS.index(j)]]) == 0
        assert np.any(rm.C[DOFS.index(i), s0:s1] != 0)
    # no coupling between blocks
    for (s0, s1) in rm.blocks.values():
        outside = np.ones(rm.n_states, bool)
        outside[s0:s1] = False
        assert np.count_nonzero(rm.A[s0:s1][:, outside]) == 0
    assert set(rm.blocks) == {*PARTS, ("Pitch", "Surge")}


def test_unsymmetric_fit_uses_each_coupling_as_given():
    parts = dict(PARTS)
    parts[("Pitch", "Surge")] = ([-1.0, 0.0], poly_from_poles([-0.9, -0.2]))
    fits = {k: coupling(*k, *v) for k, v in parts.items()}
    rm = radiation_model(
        RadiationFit(couplings=fits, dofs=DOFS, added_mass_inf=np.eye(3), symmetric=False)
    )
    E = expected(parts, symmetric=False)
    assert np.abs(rm.frequency_response(W) - E).max() <= REL * np.abs(E).max()


def test_same_denominator_in_one_column_shares_states():
    den = poly_from_poles([-0.3 + 0.8j, -0.3 - 0.8j])
    parts = {("Surge", "Surge"): ([1.0, 0.0], den), ("Pitch", "Surge"): ([-0.5, 0.0], den)}
    fits = {k: coupling(*k, *v) for k, v in parts.items()}
    rm = radiation_model(
        RadiationFit(couplings=fits, dofs=DOFS, added_mass_inf=np.eye(3), symmetric=False)
    )
    assert rm.n_states == 2
    assert rm.blocks[("Surge", "Surge")] == rm.blocks[("Pitch", "Surge")]
    assert rm.info["shared"] == [["Pitch", "Surge"]]
    E = expected(parts, symmetric=False)
    assert np.abs(rm.frequency_response(W) - E).max() <= REL * np.abs(E).max()


def test_subset_of_couplings_and_errors():
    fits = {k: coupling(*k, *v) for k, v in PARTS.items()}
    fit = RadiationFit(couplings=fits, dofs=DOFS, added_mass_inf=np.eye(3))
    rm = radiation_model(fit, couplings=[("Heave", "Heave")])
    assert rm.n_states == 4 and list(rm.blocks) == [("Heave", "Heave")]
    with pytest.raises(ModelError, match="no fit for"):
        radiation_model(fit, couplings=[("Heave", "Surge")])
    with pytest.raises(ModelError, match="outside"):
        radiation_model(fit, couplings=[("Sway", "Sway")])
    with pytest.raises(ModelError, match="RadiationFit"):
        radiation_model(fits)  # type: ignore[arg-type]


@st.composite
def random_parts(draw):
    n = draw(st.integers(1, 4))
    dofs = tuple(f"d{k}" for k in range(n))
    parts = {}
    for a in range(n):
        for b in range(n):
            if a != b and not draw(st.booleans()):
                continue
            npairs = draw(st.integers(0, 2))
            nreal = draw(st.integers(1 if npairs == 0 else 0, 2))
            sig = st.floats(0.05, 3.0)
            poles = []
            for _ in range(npairs):
                s, w = draw(sig), draw(st.floats(0.1, 5.0))
                poles += [complex(-s, w), complex(-s, -w)]
            poles += [-draw(sig) for _ in range(nreal)]
            den = poly_from_poles(poles)
            order = den.size - 1
            # num = s·P'(s), deg P' = n − 2 (zero at s = 0, relative degree one)
            coeff = st.floats(-10, 10).filter(lambda x: abs(x) > 0.1)
            coef = draw(st.lists(coeff, min_size=order, max_size=order))
            num = np.array([*coef[: order - 1], 0.0]) if order > 1 else np.array([coef[0]])
            if order == 1:
                continue  # a first-order K̂ cannot have both a zero at 0 and relative degree 1
            parts[(dofs[a], dofs[b])] = (num, den)
    return dofs, parts


@settings(max_examples=40, deadline=None)
@given(random_parts())
def test_property_assembly_equals_parts(case):
    dofs, parts = case
    fits = {k: coupling(*k, *v) for k, v in parts.items()}
    ainf = np.eye(len(dofs))
    rm = radiation_model(
        RadiationFit(couplings=fits, dofs=dofs, added_mass_inf=ainf, symmetric=False)
    )
    w = np.logspace(-2, 1.5, 60)
    H = rm.frequency_response(w)
    # couplings of one column with the same denominator share states (see radiation_model)
    shared = sum(len(parts[tuple(k)][1]) - 1 for k in rm.info["shared"])
    assert rm.n_states == sum(len(v[1]) - 1 for v in parts.values()) - shared
    for a, i in enumerate(dofs):
        for b, j in enumerate(dofs):
            if (i, j) not in parts:
                # exactly zero in exact arithmetic; the eigendecomposition of the whole A mixes
                # blocks with equal poles, leaving rounding of the size of the other entries
                assert np.abs(H[:, a, b]).max() <= REL * np.abs(H).max()
                continue
            # the assembly adds nothing to the error of its parts' realisations (1e-10). How
            # well each SISO realisation matches num/den is `realize`'s own business: with
            # random poles 1e-5 apart its modal form loses 1e-3 (residues of 1e5 that cancel),
            # so that is checked in the known-truth tests above, with separated poles.
            part = fits[(i, j)].frequency_response(w)
            assert np.abs(H[:, a, b] - part).max() <= REL * np.abs(part).max()
