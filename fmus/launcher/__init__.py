"""auvdock_launcher: the launcher (docking cage) motion and the ocean current, plain numpy
(installed from fmus/launcher)."""
