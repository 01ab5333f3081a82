# parameters.py - gains of the sliding-mode controller, with the reasoning behind each
"""Design constants of the SMC (paper sec. 3 and 5); SI units, rad, rad/s.

Per mode: the poles of the sliding dynamics A11_bar (reduced-order pole
placement), the reaching rate lam (Phi = -lam, eq. 3.11), the switching gain r
(eq. 3.12, in units of s_dot) and the boundary-layer half-width phi (in units
of s).  Inside the layer the switching term is linear, r s / phi, so the
reaching dynamics there are s_dot = -(lam + r/phi) s.

How the numbers were chosen:
* r is 1.2 x the eq. 3.12 minimum (surge 1.3 x) for the plant against the
  controller's identified design model, nominal and +-20 % on its added-mass,
  damping, lift and thrust groups, over the lane-change envelope
  (``auvdock analyse`` computes it: surge 0.092, dive 1.18, steer 1.14, roll
  0.77; against the plant's own model they would be 0.09, 0.90, 1.09, 0.68);
* phi then follows from the layer gain r/phi, which sets the loop bandwidth
  lam + r/phi: 1.4 (surge, under the 1 s propeller lag), 3 (dive, steer) and
  4 1/s (roll).  At 10 Hz with one step of delay the discrete loops keep
  |z| < 0.98; a layer 20x thinner makes the commands chatter (tested).
"""
from dataclasses import dataclass
import math

__all__ = ["ModeGains", "SmcGains", "DEFAULT_GAINS"]


@dataclass(frozen=True)
class ModeGains:
    """Gains of one mode."""

    poles: tuple     # sliding poles [1/s]: one per unmatched state (n - 1, plus 1 with integral)
    lam: float       # reaching rate, Phi = -lam [1/s]
    r: float         # switching gain [units of s per s]
    phi: float       # boundary-layer half-width [units of s]
    integral: bool = False   # augment the mode with the integral of its tracked error


@dataclass(frozen=True)
class SmcGains:
    """All modes, plus the design point and the guards on large errors."""

    u_design: float = 2.0          # design speed [m/s], the paper's lane change (sec. 5.1)
    # Surge: s = (u - u_ref) + S_zeta int(u - u_ref) [m/s]; the 1 s propeller
    # lag sets how fast it may be.
    surge: ModeGains = ModeGains((-0.2,), 0.4, 0.12, 0.12, True)
    # Dive: s = q + S_gamma (gamma - gamma_d) + S_Z e_Z + S_zeta int(e_Z) [rad/s], gamma the
    # flight-path angle.
    # Poles about 3 s: a 2 m depth change in about 15 s, well inside the
    # +-30 deg planes; the integral (slowest pole) removes the steady offset a
    # wrong buoyancy, lift or added mass would leave inside the boundary layer.
    dive: ModeGains = ModeGains((-0.35, -0.4, -0.45), 1.5, 1.42, 0.947, True)
    # Steer: s = r + S_chi (chi - chi_d) + S_Y e_Y + S_zeta int(e_Y) [rad/s], chi the course.
    steer: ModeGains = ModeGains((-0.35, -0.4, -0.45), 1.5, 1.37, 0.913, True)
    # The steer poles after a go-around (None: the same as the first approach).
    # A heavy, low-lift hull (added mass +10-20 %, lift -10-20 %) in a short
    # swell has its fins at the stall limits: the steer poles above drive it
    # into a +-30 deg yaw limit cycle, and it misses.  Slower poles bring it in,
    # but cost accuracy where the hull has its authority (figures in
    # docs/design/tuning-rationale.md).  So the first approach flies the poles
    # above, and a missed one tells the autopilot to come in gentler.
    retry_steer_poles: tuple = (-0.25, -0.3, -0.35)
    # The dive mode of an approach down the docking axis from the run-in, after a
    # homing (None: the same as above).  Such an approach is settled
    # on the axis 10 m out, and the swell's residual dominates its miss: faster poles
    # reject more of a 6-9 s swell (|jw - p| grows with |p|).  A docking start still
    # has up to 1 m of depth to make up in 10 m, where the same poles overshoot,
    # so it keeps the poles above.  The steer mode keeps its poles: faster ones lose
    # first attempts of low-lift hulls, outside the mouth.  On the faster surface
    # eq. 3.12 asks for r >= 2.04 (``auvdock analyse``); r is 1.2 x that, and phi
    # keeps the layer gain r / phi at 1.5 1/s, so inside the layer the loop is the
    # one measured.  After a go-around the dive mode keeps the gains above: in the
    # heavy, low-lift corner the faster poles make more runs miss all their
    # approaches.  The measured trade-offs are in docs/design/tuning-rationale.md.
    approach_dive: ModeGains = ModeGains((-0.5, -0.6, -0.7), 1.5, 2.45, 1.633, True)
    # Roll: s = p + S_phi phi [rad/s]; the roll mode must be faster than the
    # others, it keeps the dive and steer modes decoupled.
    roll: ModeGains = ModeGains((-1.0,), 2.0, 0.93, 0.465)
    # Cross-track errors enter the surfaces clipped to +-e_max: beyond it the
    # vehicle approaches its line at a fixed angle (about atan(S_Y e_max /
    # S_psi)), which keeps the commands out of long saturation.
    e_max: float = 1.0             # [m]
    # The integral states integrate only while the tracked error is inside
    # this band (m for positions; the surge uses a tenth of it, in m/s), so a
    # lane change does not wind them up and overshoot.
    e_int: float = 0.25
    # The propeller's 1 s lag would let the fin drag of a manoeuvre slow the
    # vehicle before the thrust catches up; the command leads it so that the
    # speed responds as a lag of T_prop_closed (a faster value chatters).
    T_prop_closed: float = 0.3            # [s]
    fin_max: float = math.radians(30.0)   # paper sec. 5
    n_max: float = 20.0                   # paper sec. 5 [rps]
    # Fin commands are kept within fin_stall + stall_margin of the fin's local
    # flow angle (None: only +-fin_max).  Beyond the stall a deeper deflection
    # adds no lift, but a fin driven to 30 deg takes the servo's slew time to
    # come back through the useless range when the turn must be reversed
    stall_margin: float = math.radians(3.0)            # [rad]
    # The stall angle the autopilot assumes: the fins stall at an effective angle
    # of attack above about 12 deg (Prestero 2001, sec. 9.5, tank tests)
    fin_stall: float = math.radians(12.0)              # [rad]
    # Time constant of the estimate of the design model's error in the body
    # accelerations (None: no estimate), see sliding_mode.ModelErrorEstimator
    model_error_tau: float = 0.3         # [s]
    # Take the turning of the ground velocity by the water's acceleration (a
    # wave) out of the pitch and yaw rate references (see
    # SlidingModeController.errors); False leaves it to the feedback
    flow_turn_feedforward: bool = True

    def mode(self, name):
        """The ModeGains of mode ``name``."""
        return getattr(self, name)


DEFAULT_GAINS = SmcGains()
