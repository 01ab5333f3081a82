"""auvdock_smc: the sliding-mode autopilot as plain numpy/scipy (installed from fmus/smc_controller)."""
