# design.py - sliding surfaces in regular form (paper sec. 3.1, eqs. 3.5-3.10)
"""Linearisation, regular-form transformation by QR, and reduced-order pole placement.

For one control mode with linear model x_dot = A x + B u (m inputs), the
orthogonal T_r from the QR decomposition of B gives T_r B = [0; B2] (eq. 3.5);
in z = T_r x = [x1; x2] the model is

    x1_dot = A11 x1 + A12 x2            (unmatched part)
    x2_dot = A21 x1 + A22 x2 + B2 u     (matched part)            (eq. 3.7)

With s = S1 x1 + S2 x2 (eq. 3.8) and s = 0, x2 = -S2^-1 S1 x1 and the sliding
dynamics are x1_dot = A11_bar x1, A11_bar = A11 - A12 S2^-1 S1 (eq. 3.9):
choosing K = S2^-1 S1 is pole placement for the pair (A11, A12).
"""
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import place_poles

from auvdock_fmu_base.signals import RIGID_BODY_STATES

__all__ = ["MODES", "ModeSpec", "SurfaceDesign", "linearize", "regular_form",
           "sliding_surface", "mode_model", "with_integral"]


@dataclass(frozen=True)
class ModeSpec:
    """A decoupled control mode (paper Table 3): its states and its input.

    Table 3 drops the heave and sway velocities w and v; the controller
    measures them and tracks the flight-path angle and course of the ground
    velocity in place of theta and psi (see ``sliding_mode``), which feeds w
    and v back without adding states.
    """

    name: str
    states: tuple      # names among the plant's 12 rigid-body states
    rate: str          # the matched (rate) state, whose coefficient in S is 1
    # 'n', 'delta_s' (= delta_sp + delta_ss), 'delta_r', 'delta_rol' (= delta_sp - delta_ss)
    input: str
    tracked: str       # the state whose error may be integrated (integral action)


MODES = (
    ModeSpec("surge", ("u",), "u", "n", "u"),
    ModeSpec("dive", ("q", "theta", "Z"), "q", "delta_s", "Z"),
    ModeSpec("steer", ("r", "psi", "Y"), "r", "delta_r", "Y"),
    ModeSpec("roll", ("p", "phi"), "p", "delta_rol", "phi"),
)

RIGID_STATES = RIGID_BODY_STATES
CONTROL_INPUTS = ("n", "delta_s", "delta_r", "delta_rol")


def linearize(f: Callable[[np.ndarray, np.ndarray], np.ndarray], x0: np.ndarray, u0: np.ndarray,
              eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference Jacobians A = df/dx, B = df/du of x_dot = f(x, u) at (x0, u0)."""
    x0, u0 = np.asarray(x0, float), np.asarray(u0, float)
    f0 = np.asarray(f(x0, u0))
    A = np.zeros((f0.size, x0.size))
    B = np.zeros((f0.size, u0.size))
    for i in range(x0.size):
        d = np.zeros_like(x0)
        d[i] = eps * max(1.0, abs(x0[i]))
        A[:, i] = (f(x0 + d, u0) - f(x0 - d, u0)) / (2 * d[i])
    for j in range(u0.size):
        d = np.zeros_like(u0)
        d[j] = eps * max(1.0, abs(u0[j]))
        B[:, j] = (f(x0, u0 + d) - f(x0, u0 - d)) / (2 * d[j])
    return A, B


def mode_model(A_full: np.ndarray, B_full: np.ndarray, mode: "ModeSpec") -> tuple[np.ndarray, np.ndarray]:
    """The (A, B) block of one mode from the 12-state rigid-body linearisation.

    Couplings to the other states are dropped here (the decoupling of Table 3);
    the analysis treats them as the unmatched uncertainty of eq. 3.13.
    """
    idx = [RIGID_STATES.index(s) for s in mode.states]
    j = CONTROL_INPUTS.index(mode.input)
    return A_full[np.ix_(idx, idx)], B_full[np.ix_(idx, [j])]


def with_integral(A: np.ndarray, B: np.ndarray, mode: "ModeSpec") -> tuple[np.ndarray, np.ndarray]:
    """Append the integral of the tracked error as a last state: zeta_dot = e_tracked.

    A constant model error then leaves no steady offset on the surface:
    at rest s = S_zeta zeta absorbs it while the tracked error is zero.
    """
    n = A.shape[0]
    A_aug = np.zeros((n + 1, n + 1))
    A_aug[:n, :n] = A
    A_aug[n, mode.states.index(mode.tracked)] = 1.0
    return A_aug, np.vstack([B, np.zeros((1, B.shape[1]))])


def regular_form(A: np.ndarray, B: np.ndarray) -> tuple:
    """T_r (orthogonal) with T_r B = [0; B2], and the blocks of T_r A T_r^T.

    Returns
    -------
    Tr : ndarray (n, n)
    A11, A12, A21, A22, B2 : ndarray
        Blocks of eq. 3.7, x1 of size n - m, x2 of size m.
    """
    A, B = np.atleast_2d(A), np.atleast_2d(B)
    n, m = B.shape
    if np.linalg.matrix_rank(B) < m:
        raise ValueError(f"B must have full column rank {m}")
    Q, _ = np.linalg.qr(B, mode="complete")
    # Q^T B = [R; 0]; move the m range rows last so the matched part is x2
    Tr = np.vstack([Q[:, m:].T, Q[:, :m].T])
    At, Bt = Tr @ A @ Tr.T, Tr @ B
    k = n - m
    return Tr, At[:k, :k], At[:k, k:], At[k:, :k], At[k:, k:], Bt[k:, :]


@dataclass(frozen=True)
class SurfaceDesign:
    """s = S x for one mode, with its regular-form pieces."""

    S: np.ndarray        # (m, n), in the mode's original coordinates
    S1: np.ndarray       # (m, n-m)
    S2: np.ndarray       # (m, m)
    Tr: np.ndarray
    A11_bar: np.ndarray  # sliding dynamics x1_dot = A11_bar x1
    A: np.ndarray
    B: np.ndarray


def sliding_surface(A: ArrayLike, B: ArrayLike, poles: Sequence[float],
                    rate_index: int = 0) -> "SurfaceDesign":
    """Place the sliding dynamics A11_bar at ``poles``; scale S so its rate entry is 1.

    Parameters
    ----------
    A, B : array_like
        Mode model, B of full column rank m (here m = 1).
    poles : sequence of float
        n - m poles of A11_bar (rad/s, negative real parts); empty for n = m.
    rate_index : int
        Index of the rate state whose coefficient in S is normalised to 1, so
        that s reads in rate units (e.g. rad/s for the dive mode).
    """
    A, B = np.atleast_2d(np.asarray(A, float)), np.atleast_2d(np.asarray(B, float))
    Tr, A11, A12, _, _, _ = regular_form(A, B)
    n, m = B.shape
    if n == m:
        K = np.zeros((m, 0))
    else:
        if len(poles) != n - m:
            raise ValueError(f"need {n - m} poles, got {len(poles)}")
        # place_poles needs the poles distinct for a single input; it handles one state directly
        if n - m == 1:
            K = np.atleast_2d((A11[0, 0] - poles[0]) / A12[0, 0])
        else:
            K = place_poles(A11, A12, poles).gain_matrix
    S2 = np.eye(m)
    S1 = S2 @ K
    S = np.hstack([S1, S2]) @ Tr
    scale = S[0, rate_index]
    if abs(scale) < 1e-12:
        raise ValueError("the designed surface has no rate term")
    S, S1, S2 = S / scale, S1 / scale, S2 / scale
    return SurfaceDesign(S, S1, S2, Tr, A11 - A12 @ np.linalg.solve(S2, S1), A, B)
