"""auvdock_plant: the REMUS 100 6-DOF plant as plain numpy (installed from fmus/auv_plant)."""
