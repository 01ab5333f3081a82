# vehicle.py - published REMUS 100 figures that more than one FMU needs
"""Datasheet figures of the vehicle, not model coefficients.

The plant, the controller and the docking station each need where the
vehicle's nose is: the station judges the nose's entry, the guidance flies the
nose (not the CB) onto the docking axis.  These are facts of the hull a
vehicle's operator has from its drawings; the plant's hydrodynamic
coefficients stay in the plant.
"""

__all__ = ["NOSE_OFFSET", "FIN_POST_X"]

# nose ahead of the centre of buoyancy, the body origin [m]: Prestero (2001),
# Tab. 2.4 / A.3, x_cb = -0.611 m from the nose (hull 1.33 m, Tab. 2.1).
# Not half the hull length (0.665 m): the CB is aft of mid-length, so that
# would put the judged "nose" 5.4 cm ahead of the real one
NOSE_OFFSET = 0.611

# the fin post (the fins' axis) behind the CB [m]: Prestero (2001), Tab. 2.2.  The
# autopilot needs it for the local flow angle at its fins (the stall window)
FIN_POST_X = -0.638
