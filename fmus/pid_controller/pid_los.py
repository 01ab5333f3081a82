# pid_los.py - the classical baseline: PID autopilots with integral line-of-sight guidance
"""A PID/ILOS autopilot for the REMUS 100 (Fossen 2021, ch. 12 and 15), the baseline the SMC
is measured against.

Loops, each a classical single-input loop:

* **surge**: PI on the speed through the water, with the propeller speed of straight
  flight fed forward (n = n_per_speed * u_ref);
* **course**: integral line-of-sight (ILOS) to the path,
  chi_d = psi_p - atan((e_y + sigma y_int) / Delta), y_int' = Delta e_y / ((e_y + sigma y_int)^2 + Delta^2),
  with the path's own velocity fed forward (a drifting launcher), and the course of the
  ground velocity tracked (so a current's crab needs no integral); then a PID from the
  course error to the rudder, the path's turn rate fed forward;
* **depth**: the same ILOS in the vertical plane to a flight-path angle command, then a
  PID to the stern planes' mean angle (its integral holds the trim);
* **roll**: PD on the stern planes' difference.

Each inner loop is designed on the double integrator theta'' = a theta' + b delta of the
design model's linearisation (see ``auvdock.pid_design``): the PID places the closed-loop
poles at -omega (three-fold), so Kd = 3 omega + a, Kp = 3 omega^2 (+ the restoring term),
Ki = omega^3, divided by the control effectiveness b.  The effectiveness grows with the
square of the speed through the water; the gains are scheduled with it.

Anti-windup: an integral runs only while its loop's command is inside the limits (the
ILOS integrals also only near the path, ``ilos_band``), and is clamped.
"""
from dataclasses import dataclass
import math
from typing import Annotated

import numpy as np

from auvdock_fmu_base.kinematics import rotation_zyx, ssa
from auvdock_fmu_base.state_codec import Shape

__all__ = ["PidGains", "PidLosAutopilot", "PidState"]


@dataclass(frozen=True)
class PidGains:
    """Gains of the PID/ILOS autopilot (SI units, rad).  Loop gains are in accelerations per
    error ([1/s^2] per rad, [1/s] per rad/s, [1/s^3] per rad s), divided at run time by the
    control effectiveness b at the present speed."""

    u_design: float = 2.0          # [m/s] speed of the linearisation the gains come from
    n_per_speed: float = 7.57      # [rps/(m/s)] propeller speed of straight flight, fed forward
    surge_kp: float = 3.2          # [rps/(m/s)]
    surge_ki: float = 2.7          # [rps/m]
    lookahead: float = 8.0         # [m] ILOS lookahead distance Delta, horizontal
    ilos_sigma: float = 0.5        # ILOS integral gain (Fossen's kappa/sigma)
    lookahead_z: float = 8.0       # [m] ILOS lookahead distance, vertical
    ilos_sigma_z: float = 0.5
    yaw_b: float = -2.77           # [1/s^2 per rad] r' per rudder angle at u_design
    yaw_a: float = -0.714          # [1/s] r' per r
    yaw_omega: float = 1.0         # [rad/s] closed-loop heading poles (three-fold)
    # share of the heading loop's integral kept: the ILOS integral already takes out a steady
    # cross-track error, and two integrators in the lateral loop ran a +-3.5 deg, 16 s yaw
    # limit cycle in the lane change (0.14 m of e_Y from 40 s)
    yaw_ki_share: float = 0.0
    pitch_b: float = -2.70         # [1/s^2 per rad] q' per mean stern-plane angle at u_design
    pitch_a: float = -0.543        # [1/s] q' per q
    pitch_k: float = -0.722        # [1/s^2] q' per theta (restoring)
    pitch_omega: float = 1.0       # [rad/s]
    roll_b: float = 6.96           # [1/s^2 per rad] p' per stern-plane difference at u_design
    roll_a: float = -1.335         # [1/s] p' per p
    roll_k: float = -24.4          # [1/s^2] p' per phi (restoring)
    roll_zeta: float = 0.7         # closed-loop roll damping ratio (PD: damping only)
    fin_max: float = math.radians(30.0)
    theta_max: float = math.radians(25.0)   # pitch command limit
    n_max: float = 20.0
    int_max: float = 5.0           # clamp of each integral state (its own units)
    # the ILOS integrals run only within this of the path [m]: in a large transient (a lane
    # change of 2 m) they would wind up and overshoot (59 % in depth without it)
    ilos_band: float = 0.5

    def inner(self, a, k, omega):
        """(Kp, Kd, Ki) in accelerations for poles at -omega (three-fold), damping a and
        restoring k (the control effectiveness b divides them at run time)."""
        return 3 * omega ** 2 + k, 3 * omega + a, omega ** 3


@dataclass
class PidState:
    """What a PidLosAutopilot carries between steps (its attributes of the same names): the
    integrals of the surge, heading and pitch loops and of the horizontal and vertical ILOS,
    and the commands applied [rps, rad]."""

    i_u: float
    i_psi: float
    i_theta: float
    y_int: float
    z_int: float
    applied: Annotated[np.ndarray, Shape((4,))]


class PidLosAutopilot:
    """One :meth:`update` per control step; the same reference as the SMC's (TrackReference)."""

    def __init__(self, gains=PidGains()):
        self.g = gains
        self.i_u = self.i_psi = self.i_theta = 0.0
        self.y_int = self.z_int = 0.0
        self.applied = np.zeros(4)

    def update(self, y, ref, h, current=(0.0, 0.0, 0.0), current_rate=(0.0, 0.0, 0.0)):
        """Commands [n, delta_r, delta_sp, delta_ss] from the measured state y (12) and ref."""
        g = self.g
        u, v, w, p, q, r = (float(c) for c in y[0:6])
        X, Y, Z, phi, theta, psi = (float(c) for c in y[6:12])
        # speed through the water, and the effectiveness of the fins at it
        u_w = u - float((rotation_zyx(phi, theta, psi).T @ np.asarray(current, float))[0])
        scale = max(u_w, 0.5 * g.u_design) ** 2 / g.u_design ** 2
        # path-frame errors (as the SMC's): cross-track to starboard, depth below the path
        sp, cp = math.sin(ref.psi), math.cos(ref.psi)
        e_y = -sp * (X - ref.point[0]) + cp * (Y - ref.point[1])
        e_z = Z - ref.point[2]

        # the course and flight-path angle of the ground velocity: a current's crab and a
        # heave's climb are then the loops' own business, not the integrals'
        R = rotation_zyx(phi, theta, psi)
        Xd, Yd, Zd = R @ np.array([u, v, w])
        U_h = max(math.hypot(Xd, Yd), 0.3)
        U = max(math.sqrt(Xd * Xd + Yd * Yd + Zd * Zd), 0.3)
        chi, gam = math.atan2(Yd, Xd), math.atan2(-Zd, U_h)
        # ILOS, horizontal and vertical, with the path's own motion (a drifting, heaving
        # launcher) fed forward: the course and climb that hold the moving path
        vr = ref.velocity
        v_n = -sp * vr[0] + cp * vr[1]
        D, Dz = g.lookahead, g.lookahead_z
        ey_i, ez_i = e_y + g.ilos_sigma * self.y_int, e_z + g.ilos_sigma_z * self.z_int
        psi_d = ref.psi + math.asin(min(max(v_n / U_h, -0.9), 0.9)) - math.atan(ey_i / D)
        theta_d = (ref.gamma - math.asin(min(max(vr[2] / U, -0.9), 0.9)) + math.atan(ez_i / Dz))
        theta_d = min(max(theta_d, -g.theta_max), g.theta_max)

        # heading PID -> rudder
        kp, kd, ki = g.inner(g.yaw_a, 0.0, g.yaw_omega)
        ki *= g.yaw_ki_share
        e_psi = ssa(chi - psi_d)
        b = g.yaw_b * scale
        dr_free = -(kp * e_psi + kd * (r - ref.psi_rate)) / b
        dr = dr_free - ki * self.i_psi / b
        dr_sat = min(max(dr, -g.fin_max), g.fin_max)
        # pitch PID -> mean stern-plane angle
        kp, kd, ki = g.inner(g.pitch_a, g.pitch_k, g.pitch_omega)
        e_th = gam - theta_d
        b = g.pitch_b * scale
        ds = -(kp * e_th + kd * (q - ref.gamma_rate) + ki * self.i_theta) / b
        # roll PD -> stern-plane difference
        wn = math.sqrt(max(-g.roll_k, 1e-6))
        kd_roll = 2 * g.roll_zeta * wn + g.roll_a
        drol = -(kd_roll * p) / (g.roll_b * scale)
        # the planes: the mean has priority over the difference
        ds_sat = min(max(ds, -g.fin_max), g.fin_max)
        room = g.fin_max - abs(ds_sat)
        drol_sat = min(max(drol, -2 * room), 2 * room)
        # surge PI -> propeller
        e_u = ref.u_ref - u_w
        n = g.n_per_speed * ref.u_ref + g.surge_kp * e_u + g.surge_ki * self.i_u
        n_sat = min(max(n, -g.n_max), g.n_max)

        # integrals, conditionally (anti-windup) and clamped
        def clamp(x):
            return min(max(x, -g.int_max), g.int_max)
        if dr == dr_sat:
            self.i_psi = clamp(self.i_psi + h * e_psi)
        if ds == ds_sat:
            self.i_theta = clamp(self.i_theta + h * e_th)
        if n == n_sat:
            self.i_u = clamp(self.i_u + h * e_u)
        if dr == dr_sat and abs(e_y) < g.ilos_band:
            self.y_int = clamp(self.y_int + h * D * e_y / (ey_i ** 2 + D ** 2))
        if ds == ds_sat and abs(e_z) < g.ilos_band:
            self.z_int = clamp(self.z_int + h * Dz * e_z / (ez_i ** 2 + Dz ** 2))
        self.applied = np.array([n_sat, dr_sat, ds_sat + 0.5 * drol_sat, ds_sat - 0.5 * drol_sat])
        return self.applied.copy()
