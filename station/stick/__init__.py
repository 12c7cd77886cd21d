"""The USB memory stick as a machine: the operator carries the program from this station to
the machine on a stick (what most shop floors mean by "USB").

* ``names``    the names a machine's file list can show (short, ASCII, unique on the stick)
* ``verify``   the check a program passes before it is written (decode + virtual bed)
* ``mount``    is the folder a mounted stick, writable, how much room (``StickStatus``)
* ``manifest`` ``knit-station.json`` on the stick: what of ours is on it
* ``export``   ``export_program``: verify, name, write through the stick writer, manifest
* ``port``     ``DrivePort``: the worker's machine for ``drive://DIR`` (export, not knit)
* ``knitted``  the operator's confirmation that an exported job was knitted
"""
