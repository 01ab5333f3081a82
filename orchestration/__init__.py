"""auvdock: generic FMI co-simulation master, SSP I/O, scenarios and CLI (installed from orchestration/)."""
__version__ = "0.1.0"
