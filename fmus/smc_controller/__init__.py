"""auvdock_smc: placeholder until its issue."""
