"""auvdock_fmu_base: FMI plumbing shared by the auvdock FMUs (installed from fmus/fmu_base)."""
