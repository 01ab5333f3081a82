# interface.py - the AuvPlant FMU's variable table (auvdock_fmu_base.variables)
"""Every variable of the AuvPlant FMU, in registration order: the inputs (the commands and the
water), the outputs (the state), then the parameters (the initial state, the uncertainty
multipliers, the integrator and the coefficient set)."""
import math

from auvdock_fmu_base.signals import COMMANDS, CURRENT, CURRENT_RATE
from auvdock_fmu_base.variables import Causality, Variable

from .dynamics import STATE_NAMES
from .integration import DEFAULT_SUB_STEP
from .parameters import REMUS100

__all__ = ["VARIABLES", "STATES", "SCALES"]

IN, OUT, PAR = Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
_FIN = REMUS100.fin_max
# the largest propeller limit ``n_max`` may be given [rps]
N_LIMIT = 30.0

# unit and description of each state output (the order of STATE_NAMES), and the declared range
# of its initial value <state>_0
STATES = {
    "u": ("m/s", "surge velocity, body frame", (-5, 5)),
    "v": ("m/s", "sway velocity, body frame", (-5, 5)),
    "w": ("m/s", "heave velocity, body frame", (-5, 5)),
    "p": ("rad/s", "roll rate, body frame", (-math.pi, math.pi)),
    "q": ("rad/s", "pitch rate, body frame", (-math.pi, math.pi)),
    "r": ("rad/s", "yaw rate, body frame", (-math.pi, math.pi)),
    "X": ("m", "north position of the CB, NED earth frame", (-1e6, 1e6)),
    "Y": ("m", "east position of the CB, NED earth frame", (-1e6, 1e6)),
    "Z": ("m", "depth of the CB, NED earth frame (positive down)", (-1e3, 1.1e4)),
    "phi": ("rad", "roll angle, ZYX Euler, NED", (-math.pi, math.pi)),
    "theta": ("rad", "pitch angle, ZYX Euler, NED (positive nose up)", (-math.radians(85), math.radians(85))),
    "psi": ("rad", "heading, ZYX Euler, NED, continuous (not wrapped)", (-2 * math.pi, 2 * math.pi)),
    "n": ("1/s", "actual propeller speed [rps]", (-N_LIMIT, N_LIMIT)),
    "delta_r": ("rad", "actual rudder angle (+ turns the nose to port)", (-_FIN, _FIN)),
    "delta_sp": ("rad", "actual port stern-plane angle (+ pitches the nose down)", (-_FIN, _FIN)),
    "delta_ss": ("rad", "actual starboard stern-plane angle (+ pitches the nose down)", (-_FIN, _FIN)),
}
# the coefficient groups an uncertainty multiplier scales (PlantModel.from_parameters)
SCALES = ("added_mass", "damping", "lift", "thrust")

_INPUTS = dict(zip(COMMANDS + CURRENT + CURRENT_RATE, (
    ("1/s", "propeller speed command [rps], saturated at +-n_max (20 rps by default)", (None, None)),
    ("rad", "rudder command, saturated at +-fin_max (30 deg by default)", (None, None)),
    ("rad", "port stern-plane command, saturated at +-fin_max (30 deg by default)", (None, None)),
    ("rad", "starboard stern-plane command, saturated at +-fin_max (30 deg by default)", (None, None)),
    ("m/s", "ocean current toward north, NED earth frame", (-5, 5)),
    ("m/s", "ocean current toward east, NED earth frame", (-5, 5)),
    ("m/s", "ocean current downward, NED earth frame", (-5, 5)),
    ("m/s2", "rate of the water velocity toward north, NED earth frame "
             "(0 for a steady current; a wave's orbital acceleration)", (-10, 10)),
    ("m/s2", "rate of the water velocity toward east, NED earth frame", (-10, 10)),
    ("m/s2", "rate of the water velocity downward, NED earth frame", (-10, 10)))))

_N_IN, _N_STATES = len(_INPUTS), len(STATE_NAMES)
_SCALES_VR = _N_IN + 2 * _N_STATES            # 42: after the inputs, the states and their starts

VARIABLES = (
    tuple(Variable(i, name, IN, text, unit=unit, min=lo, max=hi, start=0.0)
          for i, (name, (unit, text, (lo, hi))) in enumerate(_INPUTS.items()))
    + tuple(Variable(_N_IN + i, name, OUT, STATES[name][1], unit=STATES[name][0],
                     depends_on=(f"{name}_0",))
            for i, name in enumerate(STATE_NAMES))
    + tuple(Variable(_N_IN + _N_STATES + i, f"{name}_0", PAR, f"initial {STATES[name][1]}",
                     unit=STATES[name][0], min=STATES[name][2][0], max=STATES[name][2][1], start=0.0)
            for i, name in enumerate(STATE_NAMES))
    + tuple(Variable(_SCALES_VR + i, f"scale_{group}", PAR,
                     f"uncertainty multiplier on the {group.replace('_', ' ')} coefficients "
                     "(1 = nominal REMUS)", unit="1", min=0.5, max=2.0, start=1.0)
            for i, group in enumerate(SCALES))
    + (Variable(46, "sub_step", PAR, "RK4 integration sub-step inside each communication step",
                unit="s", min=1e-4, max=0.1, start=DEFAULT_SUB_STEP),
       Variable(47, "coefficient_set", PAR,
                "0: Prestero (2001) adjusted coefficients, App. B/C (default); 1: his unadjusted "
                "Tables 4.2/4.3 (less damped: sway, heave, roll, pitch, yaw resistance); 2: Hall and "
                "Anstee's DSTO-TR-2576 file (axial drag c_d 0.2, fin post at -0.6827 m, B = 302.3 N)",
                type="Integer", min=0, max=2, start=0, variability="fixed"),
       Variable(48, "unadjusted_fraction", PAR,
                "how far the set's sway, heave, roll, pitch and yaw resistance go toward Prestero's "
                "unadjusted values: each Table 8.2 factor undone to this power (0 = none, default; "
                "1 with set 0 = set 1)", unit="1", min=0.0, max=1.0, start=0.0, variability="fixed"),
       # the actuator envelope; the defaults are the paper's vehicle
       Variable(49, "fin_max", PAR, "deflection limit of every fin (30 deg by default, the paper's)",
                unit="rad", min=math.radians(1.0), max=_FIN, start=REMUS100.fin_max),
       Variable(50, "n_max", PAR, "propeller speed limit [rps] (20 by default, the paper's)",
                unit="1/s", min=1.0, max=N_LIMIT, start=REMUS100.n_max),
       Variable(51, "split_stern_plane", PAR,
                "true (default): port and starboard stern-plane halves on their own servos, their "
                "difference rolls the vehicle; false: one stern plane, both halves at the mean of "
                "their commands, no roll authority", type="Boolean", start=REMUS100.split_stern_plane,
                variability="fixed"))
)
