"""The bundled simulator's default carriage speed, one number for ``knit-sim`` and the station
config (``[machine] sim_speed``), so both simulate the same machine unless told otherwise."""

DEFAULT_SPEED = 100.0  # carriage passes per second; 0 = as fast as the host can knit
