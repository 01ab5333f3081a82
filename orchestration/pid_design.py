# pid_design.py - the PID/ILOS baseline's gains from the design model's linearisation
"""How the PID autopilot's gains are found, and its stability margins (python-control).

Procedure (``auvdock analyse --controller pid``):

1. Linearise the controller's own design model (the SMC's, identified from the plant
   FMU) at straight, level trim at ``u_design``: the same A, B as the SMC's design.
2. Read off each inner loop's double integrator, x'' = a x' + k x + b delta: yaw
   (r' per r and per rudder), pitch (q' per q, per theta and per mean stern-plane
   angle; delta_s in B is the planes' sum, so b is twice its entry), roll (p' per
   p, per phi and per plane difference).  These are ``PidGains``' ``*_a``, ``*_k`` and
   ``*_b``; the propeller speed of straight flight per speed is ``n_per_speed``.
3. Place each PID's closed-loop poles at -omega, three-fold (roll: PD for the damping
   ratio ``roll_zeta``).  omega and the ILOS lookahead were chosen on the lane change
   (the largest omega and the shortest lookahead that neither overshoot nor limit-cycle;
   the README lists the sweep).
4. Check each loop on the coupled linear model: the loop transfer function with the
   other states free, its gain and phase margins (``control.margin``), and the closed
   loop's poles.
"""
from dataclasses import asdict
import math
from typing import Optional

import control
import numpy as np

from auvdock_pid.pid_los import PidGains

__all__ = ["pid_plant_constants", "pid_loop_margins"]

# states of the rigid-body linearisation: u v w p q r X Y Z phi theta psi; inputs n, ds (sum), dr, drol
_U, _P, _Q, _R, _PHI, _THETA, _PSI = 0, 3, 4, 5, 9, 10, 11


def _linearisation(u_design):
    from auvdock_smc.design_model import load_design_model
    from auvdock_smc.sliding_mode import rigid_body_linearization
    model = load_design_model()
    trim = model.trim_at_speed(u_design)
    A, B = rigid_body_linearization(model, trim)
    return model, trim, A, B


def pid_plant_constants(u_design: float = 2.0) -> dict:
    """The ``PidGains`` fields the procedure's step 2 reads off the design model (dict)."""
    _, trim, A, B = _linearisation(u_design)
    return {"u_design": u_design, "n_per_speed": trim.n / u_design,
            "yaw_a": A[_R, _R], "yaw_b": B[_R, 2],
            "pitch_a": A[_Q, _Q], "pitch_k": A[_Q, _THETA], "pitch_b": 2.0 * B[_Q, 1],
            "roll_a": A[_P, _P], "roll_k": A[_P, _PHI], "roll_b": B[_P, 3]}


def _controller_tf(kp, kd, ki, b):
    """delta = -(kp e + kd e' + ki int e) / b as a transfer function from e to delta."""
    s = control.tf("s")
    return -(kp + kd * s + ki / s) / b


def pid_loop_margins(gains: Optional[PidGains] = None) -> dict:
    """Gain and phase margins of each inner loop on the coupled linear design model.

    Returns
    -------
    dict
        loop -> {"gain_margin": ..., "phase_margin_deg": ..., "crossover_radps": ...} for
        yaw, pitch and roll, each loop alone (the others open); and "all_loops" ->
        {"slowest_pole": ..., "closed_loop_stable": bool}, the three closed together.

    Notes
    -----
    The loops are checked on heading and pitch.  The FMU's outer loops track the course
    and the flight-path angle of the ground velocity, which follow heading and pitch
    with the sideslip and the angle of attack; the linear check leaves that out.
    """
    from auvdock_pid.pid_los import PidGains
    g = gains or PidGains()
    _, _, A, B = _linearisation(g.u_design)
    # the positions do not feed back: leave them out (they only add poles at 0)
    keep = [0, 1, 2, 3, 4, 5, 9, 10, 11]
    A, B = A[np.ix_(keep, keep)], B[keep]
    index = {s: i for i, s in enumerate(keep)}
    out = {}
    loops = {"yaw": (_PSI, 2, 1.0, g.inner(g.yaw_a, 0.0, g.yaw_omega), g.yaw_b, g.yaw_ki_share),
             "pitch": (_THETA, 1, 2.0, g.inner(g.pitch_a, g.pitch_k, g.pitch_omega),
                       g.pitch_b, 1.0)}
    for name, (state, col, per_plane, (kp, kd, ki), b, ki_share) in loops.items():
        # the plant from the loop's input (per mean plane angle for pitch) to its angle
        C = np.zeros((1, len(keep)))
        C[0, index[state]] = 1.0
        G = control.ss2tf(control.ss(A, B[:, [col]] * per_plane, C, 0.0))
        K = _controller_tf(kp, kd, ki * ki_share, b)
        L = -G * K          # delta = K e with e = angle - command: the loop is -G K
        gm, pm, wg, wp = control.margin(L)
        # (the loop alone, the others open: REMUS is unstable in yaw open loop, so a gain
        # margin below 1 is a lower limit of the gain, not an instability)
        out[name] = {"gain_margin": float(gm), "phase_margin_deg": float(pm),
                     "crossover_radps": float(wp)}
    out["all_loops"] = _closed_loop(A, B, index, g)
    # roll: PD on the plane difference
    wn = math.sqrt(max(-g.roll_k, 1e-6))
    kd = 2 * g.roll_zeta * wn + g.roll_a
    C = np.zeros((1, len(keep)))
    C[0, index[_PHI]] = 1.0
    G = control.ss2tf(control.ss(A, B[:, [3]], C, 0.0))
    L = G * (kd * control.tf("s")) / g.roll_b
    gm, pm, wg, wp = control.margin(L)
    out["roll"] = {"gain_margin": float(gm), "phase_margin_deg": float(pm), "crossover_radps": float(wp)}
    return out


def _closed_loop(A, B, index, g):
    """The three attitude loops closed together on the coupled linear model (the angles
    regulated about trim; the rates are measured states): its slowest pole and whether
    every pole is in the left half-plane."""
    n = A.shape[0]
    kp_y, kd_y, ki_y = g.inner(g.yaw_a, 0.0, g.yaw_omega)
    kp_t, kd_t, ki_t = g.inner(g.pitch_a, g.pitch_k, g.pitch_omega)
    kd_r = 2 * g.roll_zeta * math.sqrt(max(-g.roll_k, 1e-6)) + g.roll_a
    # inputs: dr (col 2), ds sum (col 1, = 2 x mean plane), drol (col 3); states + 2 integrals
    K = np.zeros((3, n + 2))
    K[0, index[_PSI]], K[0, index[_R]], K[0, n] = kp_y, kd_y, ki_y * g.yaw_ki_share
    K[0] /= -g.yaw_b
    K[1, index[_THETA]], K[1, index[_Q]], K[1, n + 1] = kp_t, kd_t, ki_t
    K[1] /= -g.pitch_b
    K[2, index[_P]] = kd_r / -g.roll_b
    Bu = np.column_stack([B[:, 2], 2.0 * B[:, 1], B[:, 3]])
    Acl = np.zeros((n + 2, n + 2))
    Acl[:n, :n] = A
    Acl[n, index[_PSI]] = Acl[n + 1, index[_THETA]] = 1.0
    Acl[:n] += Bu @ K
    if g.yaw_ki_share == 0.0:      # no heading integral: its state is not in the loop
        keep = [i for i in range(n + 2) if i != n]
        Acl = Acl[np.ix_(keep, keep)]
    poles = np.linalg.eigvals(Acl)
    return {"slowest_pole": float(np.max(poles.real)), "closed_loop_stable": bool(np.all(poles.real < 0))}


def defaults_match_the_procedure(rel: float = 0.02) -> tuple[bool, dict]:
    """(ok, {field: (default, from the design model)}) for PidGains' model constants."""
    from auvdock_pid.pid_los import PidGains
    d = asdict(PidGains())
    got = pid_plant_constants(d["u_design"])
    table = {k: (d[k], v) for k, v in got.items()}
    ok = all(math.isclose(a, b, rel_tol=rel) for a, b in table.values())
    return ok, table


if __name__ == "__main__":  # pragma: no cover - a quick look
    print(defaults_match_the_procedure())
    print(pid_loop_margins())
