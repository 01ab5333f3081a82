# parameters.py - REMUS 100 constants after Prestero (2001), with every adaptation stated
"""Vehicle constants of the REMUS 100 plant, each with its source.

Units are SI; body axes x forward, y starboard, z down; the body origin is
the centre of buoyancy (CB).  Angles are in radians.  The propeller speed is in
revolutions per second (rps).

Source tags
-----------
[T]    T. Prestero, "Verification of a six-degree of freedom simulation model
       for the REMUS autonomous underwater vehicle", MIT/WHOI MS thesis, 2001.
       [T-4]: Tables 4.2/4.3 (unadjusted); [T-B/C]: Appendices B and C
       (adjusted by the Table 8.2 factors).
[HA]   R. Hall and S. Anstee, DSTO-TR-2576, 2011 (REMUS coefficient file).
[F21]  T. I. Fossen, "Handbook of Marine Craft Hydrodynamics and Motion
       Control", 2nd ed., 2021, and its PythonVehicleSimulator ``remus100.py``.
[P]    The homing-and-docking paper this project implements (limits, rps).
[ADAPT] An adaptation made here, with its reasoning.

Decisions on the conflicts between copies (see ``shared/notes/remus_prestero.md``):

* Z_w|w| = -1310 kg/m, not the -131 printed in Appendix B: Table 8.2 applies
  the same x10 factor to sway and heave resistance, and the hull is
  axisymmetric, so Z_w|w| = Y_v|v| ([HA] does the same).
* M_q|q| = -188 and N_r|r| = -94 as printed in Appendix B ([T-B/C]).
* X_u|u| = -1.62 kg/m as printed (c_d = 0.11); Prestero's constant thrust
  X_prop = 3.86 N is replaced by a propeller map in rps (see below).
* The printed combined Y_uv = Z_uw = -28.6 kg/m is the body-lift part alone
  (the fin part -9.64 is missing from the printed sum).  Here the body lift
  keeps -28.6 and the fin part comes from the fin model itself, so every fin
  term (Y_uvf, Y_urf, N_uvf, N_urf, and the heave/pitch twins) is produced by
  one lift law per fin rather than tabulated twice.
* B = 306 N (Table 2.3), W = 299 N: REMUS is ballasted slightly buoyant.
"""
from dataclasses import dataclass, replace
import math

from auvdock_fmu_base.vehicle import FIN_POST_X

__all__ = ["RemusParameters", "REMUS100", "REMUS100_UNADJUSTED", "REMUS100_DSTO", "COEFFICIENT_SETS",
           "with_uncertainty", "toward_unadjusted", "TABLE_8_2_COEFFICIENTS"]

DEG = math.pi / 180.0


@dataclass(frozen=True)
class RemusParameters:
    """Constants of the REMUS 100 plant.  All values SI, angles in rad."""

    # --- environment ---------------------------------------------------------
    rho: float = 1030.0          # sea-water density [kg/m^3]; [T] Tab 2.7
    g: float = 9.81              # gravity [m/s^2]

    # --- mass, geometry, statics --------------------------------------------
    W: float = 299.0             # weight [N]; [T] Tab 2.3 ("measured")
    B: float = 306.0             # buoyancy [N]; [T] Tab 2.3 (Tab A.1 prints 308)
    x_g: float = 0.0             # CG wrt CB [m]; [T] Tab 2.5
    y_g: float = 0.0
    z_g: float = 1.96e-2
    x_b: float = 0.0             # CB is the body origin
    y_b: float = 0.0
    z_b: float = 0.0
    I_xx: float = 1.77e-1        # inertia about the origin [kg m^2]; [T] Tab 2.6
    I_yy: float = 3.45
    I_zz: float = 3.45
    length: float = 1.33         # [m]; [T] Tab 2.1
    diameter: float = 0.191      # [m]; [T] Tab 2.1

    # --- added mass [T-B/C] (Tab B.1/C.2) -------------------------------------
    X_udot: float = -9.30e-1     # [kg]
    Y_vdot: float = -3.55e1      # [kg]
    Y_rdot: float = 1.93         # [kg m/rad]
    Z_wdot: float = -3.55e1      # [kg]
    Z_qdot: float = -1.93        # [kg m/rad]
    K_pdot: float = -7.04e-2     # [kg m^2/rad]; adjusted x5 (Tab 8.2)
    M_wdot: float = -1.93        # [kg m]
    M_qdot: float = -4.88        # [kg m^2/rad]
    N_vdot: float = 1.93         # [kg m]
    N_rdot: float = -4.88        # [kg m^2/rad]

    # --- quadratic drag: axial and cross-flow [T-B/C] -------------------------
    X_uu: float = -1.62          # [kg/m]; c_d = 0.11 on A_f = 0.0285 m^2
    Y_vv: float = -1.31e3        # [kg/m]; adjusted x10 (Tab 8.2)
    Y_rr: float = 6.32e-1        # [kg m/rad^2]
    Z_ww: float = -1.31e3        # [kg/m]; x10 of Tab 4.2, see module docstring
    Z_qq: float = -6.32e-1       # [kg m/rad^2]
    K_pp: float = -1.30e-1       # [kg m^2/rad^2]; adjusted x100
    M_ww: float = 3.18           # [kg]
    M_qq: float = -1.88e2        # [kg m^2/rad^2]; as printed in App. B
    N_vv: float = -3.18          # [kg]
    N_rr: float = -9.40e1        # [kg m^2/rad^2]; adjusted x10

    # --- linear (low-speed) damping [ADAPT after F21 remus100.py] -------------
    # Prestero's hull has no linear drag; at speed its linear terms are lift.
    # Fossen adds linear damping for the low-speed regime and fades it with
    # exp(-k U).  We do the same in all six DOF, so that at cruise (U > 1 m/s,
    # fade < 5 %) the Prestero model is unchanged while a vehicle at rest is
    # still damped.  Values follow Fossen's time constants / damping ratios.
    T_surge: float = 20.0        # [s]
    T_sway: float = 20.0         # [s]
    T_heave: float = 20.0        # [s]
    zeta_roll: float = 0.3       # [-]
    zeta_pitch: float = 0.8      # [-]
    T_yaw: float = 1.0           # [s]
    linear_damping_fade: float = 3.0   # k in exp(-k U_r) [s/m]

    # --- body lift [T] Tab C.4/C.6 (body-lift parts only) ---------------------
    Y_uv_body: float = -2.86e1   # [kg/m]
    Z_uw_body: float = -2.86e1   # [kg/m]
    M_uw_body: float = -4.47     # [kg]
    N_uv_body: float = 4.47      # [kg]

    # --- fins ----------------------------------------------------------------
    # Prestero's fin lift coefficient per fin pair, Y_uu_delta_r = 9.64
    # kg/(m rad) ([T] Eq 4.44, Tab B.1).  It reproduces every tabulated fin
    # term: Y_uvf = -9.64, Y_urf = -x_fin*9.64 = 6.15, N_uuδr = x_fin*9.64,
    # N_urf = -3.93.  Each of the four fins carries half of its pair's lift.
    fin_lift_per_pair: float = 9.64   # [kg/(m rad)]
    x_fin: float = FIN_POST_X         # fin post wrt CB [m]; [T] Tab 2.2 (auvdock_fmu_base.vehicle)
    # [ADAPT] Lateral arm of each fin's centre of pressure: hull radius at the
    # fin post (Myring tail, 0.046 m) plus half the span (0.0857/2 m).  The
    # same 0.088 m is what Prestero's K_p|p| implies for r_mean (Eq 4.11).
    # It gives the split stern plane its roll moment, lift x arm.
    fin_arm: float = 0.088            # [m]
    # Effective aspect ratio and lift-curve slope ([T] Tab 2.2), used only for
    # the induced (quadratic) drag of the fins, C_Di = C_L^2 / (pi AR_e).
    fin_aspect_ratio: float = 2.21
    fin_lift_slope: float = 3.12      # c_L_alpha [1/rad]
    # [ADAPT] Stall: lift is linear in the effective angle up to fin_stall and
    # held there beyond it (no drop).  [T] sec 9.5: the fins stall at an
    # effective angle of attack above about 12 deg.
    fin_stall: float = 12.0 * DEG
    fin_max: float = 30.0 * DEG       # deflection limit [P] sec 5
    # [P] splits the stern plane into port and starboard halves, each on its own
    # servo: their difference rolls the vehicle (lift x fin_arm).  A REMUS with one
    # stern plane (False) moves both halves together, to the mean of their two
    # commands, and has no roll authority.
    split_stern_plane: bool = True

    # --- propeller [ADAPT after F21 remus100.py] ------------------------------
    # [P] commands the propeller in rps, 20 rps maximum.  Prestero has only a
    # constant thrust.  We use Fossen's (2021) REMUS propeller: D = 5.5 in,
    # Wageningen B3-71.8 at P/D = 1, K_T and K_Q linear in J, wake factor
    # 1 - w = 0.944, thrust deduction t = 0.1.  With Prestero's axial drag
    # this gives 2.6 m/s straight and level at 20 rps (test_plant_speed), so
    # the paper's 2 m/s is held at about 15 rps with margin for control.
    prop_diameter: float = 0.14       # [m]
    K_T0: float = 0.4566              # K_T at J = 0
    K_Q0: float = 0.0700              # K_Q at J = 0
    K_T_J: float = (0.1798 - 0.4566) / 0.6632   # dK_T/dJ
    K_Q_J: float = (0.0312 - 0.0700) / 0.6632   # dK_Q/dJ
    wake_factor: float = 0.944        # 1 - w
    thrust_deduction: float = 0.1     # t
    n_max: float = 20.0               # [rps]; [P] sec 5

    # --- actuators ------------------------------------------------------------
    # First-order lag: T_fin = 0.1 s, T_prop = 1.0 s as in [F21] remus100.py.
    # [ADAPT] Rate limits (not given by Prestero or Fossen): 60 deg/s for the
    # fins, the order of small-AUV fin servos (0.1 s per 6 deg); 20 rps/s for
    # the motor, full speed in 1 s.
    T_fin: float = 0.1                # [s]
    T_prop: float = 1.0               # [s]
    fin_rate_max: float = 60.0 * DEG  # [rad/s]
    prop_rate_max: float = 20.0       # [rps/s]

    @property
    def m(self) -> float:
        """Mass [kg], W/g."""
        return self.W / self.g


REMUS100 = RemusParameters()

# Prestero's other set: the coefficients of Tables 4.2/4.3 ([T-4]) before the Table 8.2
# field adjustments, as some public reproductions use them (GTRI scrimmage's UUV6DOF):
# sway and heave resistance /10, roll damping /100, roll added mass /5, pitch and yaw
# resistance as first predicted (-9.40).  A REMUS the controller was not identified on:
# far less damped in roll, pitch and yaw, and in sway and heave.
REMUS100_UNADJUSTED = replace(REMUS100, Y_vv=-1.31e2, Z_ww=-1.31e2, K_pp=-1.30e-3, K_pdot=-1.41e-2,
                              M_qq=-9.40, N_rr=-9.40)

# A third published REMUS 100: the coefficient file of [HA] (DSTO-TR-2576, after Sgarioto,
# DTA 2006).  Its hull terms are Prestero's adjusted ones (with Z_w|w| = Y_v|v|, as here),
# but it is a different vehicle description: the axial drag from c_d = 0.2 rather than
# 0.11 (X_u|u| = -rho c_d A_f / 2 = -2.94 kg/m, 1.8 times more), the fin post at
# x = -0.6827 m rather than -0.638 m (a 7 % longer moment arm for the same lift), and
# 0.75 lbf of positive buoyancy (B = W + 3.34 N = 302.3 N, against 306 N).  It is what a
# user with that file would fly, and the controller was not identified on it.
REMUS100_DSTO = replace(REMUS100, X_uu=-0.5 * 1030.0 * 0.2 * 0.0285, x_fin=-0.6827,
                        B=299.0 + 0.75 * 4.44822162)

# the plant FMU's ``coefficient_set`` parameter
COEFFICIENT_SETS = {0: REMUS100, 1: REMUS100_UNADJUSTED, 2: REMUS100_DSTO}


# the coefficients Prestero's Table 8.2 corrected to the field trials
TABLE_8_2_COEFFICIENTS = ("Y_vv", "Z_ww", "K_pp", "K_pdot", "M_qq", "N_rr")


def toward_unadjusted(p: RemusParameters, fraction: float) -> RemusParameters:
    """Return ``p`` with the Table 8.2 corrections undone to the power ``fraction``.

    Each corrected coefficient c becomes c (c_unadjusted / c_adjusted)^fraction: 0 leaves
    ``p`` as it is, 1 applied to :data:`REMUS100` gives :data:`REMUS100_UNADJUSTED`, and
    the steps between measure how far toward that set a controller holds.  The ratio is
    geometric because the corrections are factors (x10, x100, ...).
    """
    if fraction == 0.0:
        return p
    return replace(p, **{k: getattr(p, k) * (getattr(REMUS100_UNADJUSTED, k) / getattr(REMUS100, k))
                         ** fraction for k in TABLE_8_2_COEFFICIENTS})


def with_uncertainty(p: RemusParameters, *, added_mass: float = 1.0, damping: float = 1.0,
                     lift: float = 1.0, thrust: float = 1.0) -> RemusParameters:
    """Return a copy of ``p`` with coefficient groups scaled.

    Parameters
    ----------
    p : RemusParameters
    added_mass : float
        Multiplier on every added-mass coefficient (and so on C_A).
    damping : float
        Multiplier on the axial, cross-flow and linear drag.
    lift : float
        Multiplier on body lift and fin lift.
    thrust : float
        Multiplier on propeller thrust and torque.
    """
    am = ("X_udot", "Y_vdot", "Y_rdot", "Z_wdot", "Z_qdot", "K_pdot",
          "M_wdot", "M_qdot", "N_vdot", "N_rdot")
    dr = ("X_uu", "Y_vv", "Y_rr", "Z_ww", "Z_qq", "K_pp", "M_ww", "M_qq",
          "N_vv", "N_rr")
    lf = ("Y_uv_body", "Z_uw_body", "M_uw_body", "N_uv_body", "fin_lift_per_pair")
    changes = {k: getattr(p, k) * added_mass for k in am}
    changes.update({k: getattr(p, k) * damping for k in dr})
    # Linear damping is given as time constants: scaling the damping by s
    # divides the time constants by s and multiplies the damping ratios.
    changes.update(T_surge=p.T_surge / damping, T_sway=p.T_sway / damping,
                   T_heave=p.T_heave / damping, T_yaw=p.T_yaw / damping,
                   zeta_roll=p.zeta_roll * damping,
                   zeta_pitch=p.zeta_pitch * damping)
    changes.update({k: getattr(p, k) * lift for k in lf})
    changes.update(K_T0=p.K_T0 * thrust, K_T_J=p.K_T_J * thrust,
                   K_Q0=p.K_Q0 * thrust, K_Q_J=p.K_Q_J * thrust)
    return replace(p, **changes)
