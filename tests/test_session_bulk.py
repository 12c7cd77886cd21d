"""Bulk transfer through a bad line: byte corruption plus planned disconnects.

The 5 MB case is the issue's acceptance test (about 6 s since the FEC codec is vectorised, so
it runs in the default set; it covers what a smaller case would).
"""

from __future__ import annotations

from drivers.session import MachineSession, RetryPolicy, UploadProgress
from simulators.device import DeviceLoop
from simulators.faults import FaultPlan
from simulators.machine import SimulatedMachine
from simulators.samples import tube_program


def transfer(tmp_path, courses: int, corrupt: float, cuts: int):
    data = tube_program(64, courses).encode()
    faults = FaultPlan(corrupt=corrupt, disconnect_every=len(data) // (cuts + 1),
                       disconnects=cuts, seed=7)
    machine = SimulatedMachine(store=tmp_path)
    device = DeviceLoop(machine, faults).start()
    events: list = []
    session = MachineSession(device.connect_in_process, on_event=events.append,
                             retry=RetryPolicy(attempts=5, first_delay=0.01), timeout=5.0)
    try:
        session.connect()
        result = session.upload("big.k", data)
        health = session.stats()
    finally:
        session.close()
        device.stop()
    assert (tmp_path / "big.k").read_bytes() == data  # byte-identical
    assert machine.files.commit_log == [("big.k", result.sha256)]  # committed once
    # the planned cuts all happened; a loaded test machine may add a timeout reconnect
    assert device.connections >= cuts + 1, health
    assert result.resumes >= cuts and session.reconnects >= cuts, health
    resumed = [e.offset for e in events if isinstance(e, UploadProgress) and e.resumed]
    assert len(resumed) == result.resumes and all(0 < o <= len(data) for o in resumed), resumed
    if corrupt:
        assert health["frame_errors"] > 0 and health["fec_corrected"] > 0
    return data, health


def test_5mb_at_1_percent_corruption_with_3_disconnects(tmp_path):
    data, _ = transfer(tmp_path, 3200, 0.01, 3)
    assert len(data) > 5_000_000
