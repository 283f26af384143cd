"""Modal and harmonic analyses: orthonormality, static limit, resonance peak, symmetry."""

import math

import numpy as np
import pytest

from piezostage.design import THESIS_DESIGN
from piezostage.fem import harmonic_analysis, modal_analysis
from piezostage.fem._problem import BridgeProblem


def test_modes_are_mass_orthonormal(quarter_modal, material, stack, quarter_mesh):
    M = BridgeProblem(quarter_mesh, material, stack).mass()
    phi = quarter_modal.modes
    G = phi.T @ (M @ phi)
    # eigsh returns M-orthonormal vectors; round-off
    assert np.allclose(G, np.eye(phi.shape[1]), atol=1e-8)
    assert np.all(np.diff(quarter_modal.frequencies) > 0)


def test_harmonic_static_limit_equals_static(quarter_modal, quarter_static):
    h = harmonic_analysis(THESIS_DESIGN, None, None, modal=quarter_modal)
    # the static correction makes H(0) the static closing per volt; the two use different
    # solvers (spsolve vs splu), so round-off only
    assert h.magnitude[0] == pytest.approx(quarter_static.output_closing
                                           / quarter_static.voltage, rel=1e-8)


def test_resonance_peak_at_damped_frequency(quarter_modal):
    f1 = quarter_modal.frequencies[0]
    zeta = 0.086
    h = harmonic_analysis(THESIS_DESIGN, None, None, modal=quarter_modal, f_max=2 * f1,
                          n_frequencies=20001, damping_ratio=zeta)
    peak = h.frequency[np.argmax(h.magnitude)]
    # single dominant mode: |H| peaks at f1 sqrt(1 - 2 zeta^2); the other modes (>10x
    # higher) shift it by < 0.1 %, the grid step is 0.01 %
    assert peak == pytest.approx(f1 * math.sqrt(1 - 2 * zeta ** 2), rel=2e-3)
    # and the phase passes -90 deg at f1 (to the same accuracy)
    i = np.argmin(np.abs(h.frequency - f1))
    assert math.degrees(h.phase[i]) == pytest.approx(-90.0, abs=1.5)


def test_rayleigh_damping_matches_a_direct_solve(quarter_modal, material, stack, quarter_mesh):
    # second derivation: solve (K + i w (a M + b K) - w^2 M) u = f directly on the whole mesh,
    # against the modal superposition (6 modes + static correction) with Rayleigh damping
    from scipy.sparse.linalg import spsolve

    a, b = 10.0, 1e-5
    f1 = quarter_modal.frequencies[0]
    h = harmonic_analysis(THESIS_DESIGN, None, None, modal=quarter_modal, damping_ratio=None,
                          rayleigh=(a, b), f_max=2 * f1, n_frequencies=5)
    prob = BridgeProblem(quarter_mesh, material, stack)
    K, M = prob.stiffness(), prob.mass()
    free = prob.free_dofs(K)
    fv, c = prob.voltage_load(), prob.output_functional()
    for i in (1, 2, 3, 4):  # f1/2, f1 (the peak), 3 f1/2, 2 f1
        w = 2 * math.pi * h.frequency[i]
        A = (K + 1j * w * (a * M + b * K) - w**2 * M).tocsr()[free][:, free]
        direct = c[free] @ spsolve(A.tocsc(), fv[free].astype(complex))
        # the modes left out (the 7th is 36x higher) enter undamped through the static
        # correction: measured <= 4.4e-5 up to 2 f1
        assert h.response[i] == pytest.approx(direct, rel=2e-4)


def test_full_model_contains_quarter_working_mode(quarter_modal, material, stack, full_mesh):
    full = modal_analysis(THESIS_DESIGN, material, stack, n_modes=6, fmesh=full_mesh)
    # the quarter model gives the doubly symmetric modes; its first one must appear in the
    # free full model, which also has antisymmetric ones (0.5 %: different meshes)
    f1 = quarter_modal.frequencies[0]
    assert np.min(np.abs(full.frequencies / f1 - 1)) < 5e-3
    # the matching full mode is the one the stack excites
    k = int(np.argmin(np.abs(full.frequencies / f1 - 1)))
    gain = np.abs(full.output_participation * full.voltage_participation)
    assert k == int(np.argmax(gain))


def test_payload_lowers_frequency_like_added_mass(material, stack, quarter_mesh,
                                                  quarter_modal):
    m = 0.05
    loaded = modal_analysis(THESIS_DESIGN, material, stack, n_modes=2, payload_mass=m,
                            fmesh=quarter_mesh)
    f0, f1 = quarter_modal.frequencies[0], loaded.frequencies[0]
    assert f1 < f0
    # Rayleigh quotient with the unloaded mode shape: the added kinetic energy of the two
    # payloads moving with their blocks bounds f from above (Rayleigh's principle)
    phi = quarter_modal.modes[:, 0]
    prob = BridgeProblem(quarter_mesh, material, stack, payload_mass=m)
    M, K = prob.mass(), prob.stiffness()
    f_rq = math.sqrt((phi @ (K @ phi)) / (phi @ (M @ phi))) / (2 * math.pi)
    assert f1 <= f_rq * (1 + 1e-9)
    # the block is nearly rigid, so the bound is tight (measured 0.2 %)
    assert f1 == pytest.approx(f_rq, rel=2e-2)


def test_payload_for_frequency_hits_target(material, stack, quarter_mesh, quarter_modal):
    from piezostage._errors import ParameterError
    from piezostage.fem import payload_for_frequency, working_mode

    target = 132.17  # the identified model's resonant pole pair, Eq. 3.1
    m, mod = payload_for_frequency(THESIS_DESIGN, material, stack, target, fmesh=quarter_mesh,
                                   n_modes=1)
    # the search stops at 1e-4; allow 1e-3
    assert mod.frequencies[working_mode(mod)] == pytest.approx(target, rel=1e-3)
    assert 0.05 < m < 0.5  # a plausible sensor target / interface plate (measured 0.152 kg)
    with pytest.raises(ParameterError):
        payload_for_frequency(THESIS_DESIGN, material, stack,
                              2 * quarter_modal.frequencies[0], fmesh=quarter_mesh, n_modes=1)
