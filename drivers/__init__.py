"""Drivers: the Shima ``.dat`` codec, the link protocol, serial / USB / USB-drive transports and
the machine session. Imports ``planner`` (the knitting-program model), never ``simulators`` or
``station``."""
