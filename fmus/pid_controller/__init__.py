"""auvdock_pid: the classical PID/ILOS autopilot, the baseline against the SMC."""
