"""auvdock_launcher: placeholder until its issue."""
