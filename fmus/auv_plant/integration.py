# integration.py - the plant's RK4 sub-step (the integrator itself is auvdock_fmu_base.integration)
"""The sub-step the plant integrates with inside each communication step."""
from auvdock_fmu_base.integration import integrate_fixed, rk4_step

__all__ = ["DEFAULT_SUB_STEP", "rk4_step", "integrate_fixed"]

# The plant's RK4 sub-step [s]: the largest of those that tile 0.1 s keeping the
# position after a 20 s turn at 30 deg rudder within 1 mm of a 0.001 s
# reference (0.31 mm; 0.1 s gives 1.4 mm).  The fin servo's rate limit and the
# stall clip, not the smooth dynamics, set the error.
DEFAULT_SUB_STEP = 0.05
