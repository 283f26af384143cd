"""Modal and harmonic analysis of the bridge with its stack (thesis 2.8, Fig. 2.31 and 3.32).

Modes: ``K phi = omega^2 M phi`` with the mechanism's and the stack's stiffness and mass (and an
optional payload on the output block), by shift-invert Lanczos (``scipy.sparse.linalg.eigsh``)
around 0, reusing one sparse LU factorisation of K.

Harmonic response, stack voltage -> closing of the output blocks (m/V), by modal superposition
with a static correction (residual flexibility of the modes left out, so the response at 0 Hz is
the static one exactly)::

    H(w) = sum_k (c.phi_k)(phi_k.f) / (w_k^2 - w^2 + 2 j zeta_k w_k w) + (c.K^-1 f - sum_k (c.phi_k)(phi_k.f) / w_k^2)

Damping: modal, ``zeta_k = zeta`` for every mode (default 0.086, the damping ratio of the
resonant pole pair of the identified model Eq. 3.1), or Rayleigh ``C = a M + b K``, i.e.
``zeta_k = a / (2 w_k) + b w_k / 2``. The thesis notes its ANSYS damping was not right (only
structural damping was available), which is why its FRF misses the measured resonance peak.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_integer, check_positive
from ..design import BridgeGeometry, Material, StackActuator
from ._layout import FemLayout
from ._mesh import FemError, FemMesh
from ._problem import BridgeProblem
from ._static import build_bridge_mesh

__all__ = ["IDENTIFIED_DAMPING_RATIO", "HarmonicResult", "ModalResult", "harmonic_analysis",
           "modal_analysis", "payload_for_frequency", "working_mode"]

IDENTIFIED_DAMPING_RATIO = 0.086
"""Damping ratio of the complex pole pair of Eq. 3.1 (poles -71.4 +- 827.4j rad/s: 0.0860)."""


@frozen
class ModalResult:
    """Natural frequencies and mode shapes.

    Attributes
    ----------
    frequencies : numpy.ndarray
        Natural frequencies, Hz, ascending.
    modes : numpy.ndarray
        Mass-normalised mode shapes, shape (n_dofs, n_modes) (skfem DOF order).
    output_participation : numpy.ndarray
        ``c . phi_k``: closing of the output blocks per unit modal coordinate, m.
    voltage_participation : numpy.ndarray
        ``phi_k . f``: modal force per volt.
    static_gain : float
        Static closing of the output blocks per volt, m/V.
    n_nodes : int
        Nodes of the quadratic mesh.
    model, plane, mounting : str
        As given to :func:`modal_analysis`.
    payload_mass : float
        kg on each free output block.
    fmesh : FemMesh
        The mesh (for plots).
    """

    frequencies: np.ndarray
    modes: np.ndarray
    output_participation: np.ndarray
    voltage_participation: np.ndarray
    static_gain: float
    n_nodes: int
    model: str
    plane: str
    mounting: str
    payload_mass: float
    fmesh: FemMesh

    def summary(self) -> dict:
        """JSON-ready figures (SI units; arrays stay numpy arrays, see ``piezostage._json``).

        Returns
        -------
        dict
            Frequencies (Hz), each mode's static gain (m/V), the mesh and mounting.
        """
        return {
            "frequencies": self.frequencies,
            "effective_gain": self.output_participation * self.voltage_participation
            / (2.0 * math.pi * self.frequencies) ** 2,
            "static_gain": self.static_gain,
            "n_nodes": self.n_nodes,
            "model": self.model,
            "plane": self.plane,
            "mounting": self.mounting,
            "payload_mass": self.payload_mass,
        }


@frozen
class HarmonicResult:
    """Frequency response, stack voltage to closing of the output blocks.

    Attributes
    ----------
    frequency : numpy.ndarray
        Hz.
    response : numpy.ndarray of complex
        m/V.
    magnitude : numpy.ndarray
        ``|response|``, m/V.
    phase : numpy.ndarray
        rad, unwrapped, 0 at 0 Hz.
    damping : str
        The damping assumption in words.
    damping_ratios : numpy.ndarray
        zeta of each mode used.
    modal : ModalResult
        The modes the response is summed from.
    """

    frequency: np.ndarray
    response: np.ndarray
    magnitude: np.ndarray
    phase: np.ndarray
    damping: str
    damping_ratios: np.ndarray
    modal: ModalResult

    def summary(self) -> dict:
        """JSON-ready figures (SI units; arrays stay numpy arrays, see ``piezostage._json``).

        Returns
        -------
        dict
            Frequency (Hz), magnitude (m/V), phase (rad), damping, natural frequencies.
        """
        return {
            "frequency": self.frequency,
            "magnitude": self.magnitude,
            "phase": self.phase,
            "damping": self.damping,
            "damping_ratios": self.damping_ratios,
            "natural_frequencies": self.modal.frequencies,
            "static_gain": self.modal.static_gain,
            "n_nodes": self.modal.n_nodes,
        }


def modal_analysis(geometry: BridgeGeometry, material: Material, stack: StackActuator, *,
                   n_modes: int = 6, layout: FemLayout | None = None, model: str = "quarter",
                   plane: str = "stress", mounting: str = "symmetric",
                   payload_mass: float = 0.0, mesh_size_factor: float = 1.0,
                   fmesh: FemMesh | None = None) -> ModalResult:
    """First ``n_modes`` natural frequencies and mode shapes of the bridge with its stack.

    Parameters
    ----------
    geometry, material, stack
        As for :func:`static_analysis`.
    n_modes : int
        Number of modes, 1 to 50.
    layout, model, plane, mesh_size_factor, fmesh
        As for :func:`static_analysis`.
    mounting : {"symmetric", "output-fixed"}
        The quarter model only has the doubly symmetric modes (the working mode among them);
        the full model with ``"symmetric"`` is free apart from rigid-body constraints, with
        ``"output-fixed"`` the lower output block's outer face is clamped.
    payload_mass : float
        Mass on each (free) output block, kg, spread over the block.

    Returns
    -------
    ModalResult
    """
    from scipy.sparse.linalg import LinearOperator, eigsh, splu

    n = check_integer("n_modes", n_modes, low=1, high=50)
    fm = fmesh if fmesh is not None else build_bridge_mesh(
        geometry, stack, layout=layout, model=model, mesh_size_factor=mesh_size_factor)
    prob = BridgeProblem(fm, material, stack, plane=plane, mounting=mounting,
                         payload_mass=payload_mass)
    K, M = prob.stiffness(), prob.mass()
    free = prob.free_dofs(K)
    if n >= len(free) - 1:
        raise ParameterError("n_modes", n, f"< {len(free) - 1} (the DOFs of this mesh)")
    Kf = K[free][:, free].tocsc()
    Mf = M[free][:, free].tocsc()
    lu = splu(Kf)
    op = LinearOperator(Kf.shape, matvec=lu.solve, dtype=float)
    try:
        # a short Lanczos basis is enough for a few modes after shift-invert (ARPACK's default
        # of 20 vectors makes a one-mode solve about twice as slow)
        ncv = min(len(free) - 1, max(2 * n + 1, 10 if n < 5 else 20))
        # a fixed start vector: ARPACK's default is random, which changes the last digits
        v0 = np.random.default_rng(0).standard_normal(Kf.shape[0])
        lam, vec = eigsh(Kf, k=n, M=Mf, sigma=0.0, which="LM", OPinv=op, ncv=ncv, v0=v0)
    except Exception as exc:  # ArpackNoConvergence and friends
        raise FemError(f"the eigenvalue solver failed: {exc}") from exc
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    if np.any(lam <= 0):
        raise FemError("a non-positive eigenvalue: the mechanism is not held")
    modes = np.zeros((K.shape[0], n))
    modes[free] = vec
    f_v = prob.voltage_load()
    c = prob.output_functional()
    static = np.zeros(K.shape[0])
    static[free] = lu.solve(f_v[free])
    return ModalResult(
        frequencies=np.sqrt(lam) / (2.0 * math.pi),
        modes=modes,
        output_participation=c @ modes,
        voltage_participation=modes.T @ f_v,
        static_gain=float(c @ static),
        n_nodes=fm.n_nodes,
        model=fm.model,
        plane=plane,
        mounting=mounting,
        payload_mass=payload_mass,
        fmesh=fm,
    )


def harmonic_analysis(geometry: BridgeGeometry, material: Material, stack: StackActuator, *,
                      f_max: float = 150.0, n_frequencies: int = 301,
                      damping_ratio: float | None = IDENTIFIED_DAMPING_RATIO,
                      rayleigh: tuple[float, float] | None = None, n_modes: int = 12,
                      modal: ModalResult | None = None, **modal_kwargs) -> HarmonicResult:
    """FRF from stack voltage to the closing of the output blocks, 0 to ``f_max`` Hz.

    Parameters
    ----------
    geometry, material, stack
        As for :func:`static_analysis`.
    f_max : float
        Highest frequency, Hz (0-150 Hz in the thesis's Fig. 2.31).
    n_frequencies : int
        Number of equally spaced frequencies from 0 to ``f_max``.
    damping_ratio : float, optional
        Modal damping ratio of every mode (default 0.086, as the identified model Eq. 3.1).
    rayleigh : (a, b), optional
        Rayleigh damping ``C = a M + b K`` (a in 1/s, b in s) instead of modal damping.
    n_modes : int
        Modes kept in the superposition (the rest enter through the static correction).
    modal : ModalResult, optional
        Reuse a modal analysis.
    **modal_kwargs
        Passed to :func:`modal_analysis` (model, mounting, payload_mass, mesh_size_factor...).

    Returns
    -------
    HarmonicResult
    """
    fmax = check_positive("f_max", f_max, unit="Hz")
    nf = check_integer("n_frequencies", n_frequencies, low=2, high=100000)
    if (damping_ratio is None) == (rayleigh is None):
        raise ParameterError("damping", (damping_ratio, rayleigh),
                             "exactly one of damping_ratio and rayleigh")
    mod = modal if modal is not None else modal_analysis(geometry, material, stack,
                                                          n_modes=n_modes, **modal_kwargs)
    w_k = 2.0 * math.pi * mod.frequencies
    if rayleigh is not None:
        a = check_positive("rayleigh a", rayleigh[0], unit="1/s", allow_zero=True)
        b = check_positive("rayleigh b", rayleigh[1], unit="s", allow_zero=True)
        zeta = a / (2.0 * w_k) + b * w_k / 2.0
        text = f"Rayleigh C = {a:g} M + {b:g} K"
    else:
        z = check_positive("damping_ratio", damping_ratio, allow_zero=True)
        if z >= 1.0:
            raise ParameterError("damping_ratio", z, "[0, 1)")
        zeta = np.full(len(w_k), z)
        text = f"modal damping ratio {z:g} on every mode"
    f = np.linspace(0.0, fmax, nf)
    w = 2.0 * math.pi * f
    gain = mod.output_participation * mod.voltage_participation
    residual = mod.static_gain - float(np.sum(gain / w_k ** 2))
    denom = w_k[None, :] ** 2 - w[:, None] ** 2 + 2j * zeta[None, :] * w_k[None, :] * w[:, None]
    H = (gain[None, :] / denom).sum(axis=1) + residual
    return HarmonicResult(
        frequency=f,
        response=H,
        magnitude=np.abs(H),
        phase=np.unwrap(np.angle(H)),
        damping=text,
        damping_ratios=zeta,
        modal=mod,
    )


def working_mode(modal: ModalResult) -> int:
    """Index of the mode the stack drives most: largest static share ``|c.phi f.phi| / w^2``.

    Parameters
    ----------
    modal : ModalResult
        Modes of the bridge.

    Returns
    -------
    int
        Index into ``modal.frequencies``.
    """
    share = np.abs(modal.output_participation * modal.voltage_participation) / (
        2.0 * math.pi * modal.frequencies) ** 2
    return int(np.argmax(share))


def payload_for_frequency(geometry: BridgeGeometry, material: Material, stack: StackActuator,
                          target_frequency: float, *, fmesh: FemMesh,
                          mounting: str = "symmetric", plane: str = "stress",
                          n_modes: int = 4) -> tuple[float, ModalResult]:
    """Payload on each output block that puts the working mode at ``target_frequency``.

    For a rigid block on a massless spring ``1/f^2`` is linear in the added mass; two modal
    solves give that line, a third checks it and one secant step on ``1/f^2`` corrects the
    small nonlinearity. Used to ask what mass would explain a measured resonance (the
    identified model's 132 Hz, Eq. 3.1).

    Parameters
    ----------
    geometry : BridgeGeometry
        R, t, b, alpha, l_a (SI, rad).
    material : Material
        Mechanism material.
    stack : StackActuator
        The piezo stack.
    target_frequency : float
        Wanted frequency of the working mode, Hz, below its frequency without payload.
    fmesh : FemMesh
        Mesh from :func:`build_bridge_mesh` (reused by every modal solve).
    mounting : {"symmetric", "output-fixed"}
        How the full model is held.
    plane : {"stress", "strain"}
        Plane stress or plane strain.
    n_modes : int
        Modes computed per solve.

    Returns
    -------
    mass : float
        kg on each free output block.
    modal : ModalResult
        The modal analysis with that payload.
    """
    ft = check_positive("target_frequency", target_frequency, unit="Hz")

    def f_of(m: float) -> tuple[float, ModalResult]:
        mod = modal_analysis(geometry, material, stack, n_modes=n_modes, fmesh=fmesh,
                             mounting=mounting, plane=plane, payload_mass=m)
        return float(mod.frequencies[working_mode(mod)]), mod

    f0, _ = f_of(0.0)
    if ft >= f0:
        raise ParameterError("target_frequency", ft, f"< {f0:.6g} Hz (the working mode "
                             "without payload; a payload only lowers it)", unit="Hz")
    m_try = 0.01
    f1, _ = f_of(m_try)
    masses, inv = [0.0, m_try], [f0 ** -2, f1 ** -2]
    m = mod = None
    for _ in range(3):
        slope = (inv[-1] - inv[-2]) / (masses[-1] - masses[-2])
        m = masses[-1] + (ft ** -2 - inv[-1]) / slope
        if m <= 0:
            raise FemError("payload search left the physical range (m <= 0)")
        f, mod = f_of(m)
        masses.append(m)
        inv.append(f ** -2)
        if abs(f / ft - 1.0) < 1e-4:
            break
    return float(m), mod
