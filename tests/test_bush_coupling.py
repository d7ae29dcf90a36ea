"""The bush row of the 3-DOF stiffness matrix: Eq. 31, Eq. 30 and the passive contact spring.

The paper prints two bush rows (Eq. 30 and Eq. 31, docs/model.md §7). With ξ down and ζ up the
contact gap closes by ξ + ζ, so a passive normal contact is a symmetric positive semi-definite
spring between journal and bush; Eq. 31's row (−k_c cos φ, 0, k_s − k_c cos φ) is not, and once
k_c cos φ > k_s the bush diverges statically whatever μ_c. These tests pin each form and the
energy argument that separates them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from solver.params import BUSH_COUPLINGS, Dynamics
from solver.stability import modes, system_matrices

TABLE3 = json.loads((Path(__file__).resolve().parents[1] / "examples" / "table3_coeffs.json").read_text())
# Eigenvalues come from a dense 6×6 problem: a real part this small against the 5e5 1/s film
# root is zero to round-off (λ_max of a neutral mode).
NEUTRAL = 1e-6
# Contact stiffnesses swept for the energy argument: none, up to 1000 × k_s of Table 1 [N/m].
KC_SWEEP = [0.0, *np.geomspace(1e6, 5e12, 25)]


def _k(coupling: str, kc: float, phi_deg: float, mu: float) -> np.ndarray:
    _, _, K = system_matrices(TABLE3["k"], TABLE3["b"], kc, math.radians(phi_deg),
                              Dynamics(bush_coupling=coupling), mu)
    return K


def test_eq31_and_eq30_are_the_printed_rows():
    kc, phi, mu = 4.81e8, 3.0, 0.2
    c, s = math.cos(math.radians(phi)), math.sin(math.radians(phi))
    ks = Dynamics().support_stiffness
    k31, k30 = _k("eq31", kc, phi, mu), _k("eq30", kc, phi, mu)
    np.testing.assert_allclose(k31[2], [-kc * c, 0.0, ks - kc * c])  # Eq. 31
    np.testing.assert_allclose(k30[2], [-mu * kc * c, 0.0, ks - mu * kc * c])  # Eq. 30
    for K in (k31, k30):  # journal rows, the same in both
        np.testing.assert_allclose(K[0, [0, 2]] - [TABLE3["k"][0][0], 0.0], [kc * c, kc * c])
        np.testing.assert_allclose(K[1, [0, 2]] - [TABLE3["k"][1][0], 0.0],
                                   [kc * s + mu * kc * c] * 2)


def test_passive_contact_is_a_symmetric_positive_spring():
    kc, phi = 4.81e8, 4.0
    film = np.zeros((3, 3))
    film[:2, :2] = TABLE3["k"]
    film[2, 2] = Dynamics().support_stiffness
    block = _k("passive", kc, phi, 0.0) - film
    np.testing.assert_allclose(block, block.T, rtol=1e-12)
    assert np.linalg.eigvalsh(block).min() >= -1e-9 * kc
    # friction is the only non-symmetric part
    asym = _k("passive", kc, phi, 0.3) - _k("passive", kc, phi, 0.0)
    np.testing.assert_allclose(asym[1, [0, 2]], [0.3 * kc * math.cos(math.radians(phi))] * 2)
    assert np.count_nonzero(asym) == 2


@pytest.mark.parametrize("phi_deg", [0.0, 2.0, 5.0, 20.0])
def test_contact_never_destabilises_a_film_stable_point(phi_deg):
    """Energy argument: with μ_c = 0 a passive spring adds no energy, so any k_c keeps stable."""
    dyn = Dynamics(bush_coupling="passive")
    base = modes(*system_matrices(TABLE3["k"], TABLE3["b"], 0.0, math.radians(phi_deg), dyn, 0.0))
    assert base.lambda_max < 0.0  # the Table 3 film alone is stable
    for kc in KC_SWEEP:
        m = modes(*system_matrices(TABLE3["k"], TABLE3["b"], kc, math.radians(phi_deg), dyn, 0.0))
        assert m.lambda_max <= NEUTRAL, (kc, m.lambda_max)


def test_eq31_diverges_once_the_contact_outgrows_the_support():
    """The failure mode that the passive form removes: k_c cos φ > k_s, μ_c = 0."""
    ks = Dynamics().support_stiffness
    for coupling, unstable in (("eq31", True), ("passive", False)):
        m = modes(*system_matrices(TABLE3["k"], TABLE3["b"], 2.0 * ks, 0.0,
                                   Dynamics(bush_coupling=coupling), 0.0))
        assert (m.lambda_max > 0.0) is unstable, (coupling, m.lambda_max)


@pytest.mark.parametrize("coupling", BUSH_COUPLINGS)
@pytest.mark.parametrize("phi_deg", [0.0, 2.0, 5.0])
def test_table3_verdicts_hold_for_every_coupling(coupling, phi_deg):
    """Eq. 39–40: stable at μ_c = 0.05, unstable at μ_c = 0.3 (φ not printed: 0–5°)."""
    dyn = Dynamics(bush_coupling=coupling)
    for mu, stable in ((0.05, True), (0.3, False)):
        m = modes(*system_matrices(TABLE3["k"], TABLE3["b"], TABLE3["k_c"], math.radians(phi_deg),
                                   dyn, mu))
        assert m.stable is stable, (coupling, phi_deg, mu, m.lambda_max)


def test_unknown_coupling_is_refused():
    from solver import InputError

    with pytest.raises(InputError, match=r"dynamics\.bush_coupling"):
        Dynamics(bush_coupling="eq32")
