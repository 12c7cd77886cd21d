"""The machine session: host side of the link protocol, state machine, upload, job control.

Public API (the station and the CLI use only this)::

    from drivers.session import MachineSession, open_port

    session = MachineSession(open_port("socket://127.0.0.1:7000"), on_event=print)
    with session:                               # close() does the BYE round trip
        info = session.connect()                # -> MachineInfo(model, gauge, needles, ...)
        result = session.upload("sock.dat", data, progress=StderrProgress())
        session.start("sock.dat", from_course=0)   # 0 or 1 = from the beginning
        session.pause(); session.resume()       # or session.abort()
        job = session.wait_finished(timeout=600)   # JobResult, or JobFaultError(.course)
        session.status()                        # MachineStatus (course n of N, carriers, fault)
        session.stats()                         # link health: bytes, frames, retransmits, RTT

States (``states.py``; every change logged on ``drivers.session`` and emitted as
``StateChanged``)::

    disconnected → connecting → identified → idle → uploading → ready → knitting ⇄ paused
                                                                          → finished / fault

Upload: ``UPLOAD_BEGIN`` (name, size, SHA-256) → the machine's offset → chunks by offset →
``STATUS`` (its offset) → ``UPLOAD_VERIFY`` (length + SHA-256 must match) → ``UPLOAD_COMMIT``.
After a lost link the session reconnects (``RetryPolicy``: bounded, exponential backoff),
identifies again and resumes at the offset the machine holds; a commit whose reply was lost is
sent again and the machine answers OK without storing twice. Progress: ``UploadProgress``
(offset the machine acknowledged), ``KnitProgress`` (course n of N, passes, carriers),
``MachineFault`` (code, reason, course), ``JobFinished``, ``LinkLost`` (per reconnect try).
``close()`` sends BYE and handles every event before BYE_ACK, so the last one is never lost.

``open_port(url)`` picks the transport from the URL: ``knitsim://NAME`` (in-process simulator),
``socket://HOST:PORT`` (TCP), ``usb://VID:PID`` (pyusb bulk endpoints), anything else a serial
device path (``/dev/ttyUSB0``, a pty, ``COM3``). States and events: ``states.py``,
``events.py``; errors: ``errors.py`` (all ``MachineError``, exit code 4; ``FileRejectedError``
exits 3); reconnect policy: ``retry.RetryPolicy``.
"""

from drivers.session.errors import (
    DeviceError,
    FileRejectedError,
    JobFaultError,
    MachineGoneError,
    SessionStateError,
    UploadError,
)
from drivers.session.events import (
    JobFinished,
    KnitProgress,
    LinkLost,
    MachineFault,
    SessionEvent,
    StateChanged,
    UploadCommitted,
    UploadProgress,
)
from drivers.session.ports import open_port
from drivers.session.records import JobResult, MachineInfo, MachineStatus, UploadResult
from drivers.session.retry import RetryPolicy
from drivers.session.session import MachineSession
from drivers.session.states import SessionState

__all__ = [
    "DeviceError", "FileRejectedError", "JobFaultError", "JobFinished", "JobResult",
    "KnitProgress", "LinkLost", "MachineFault", "MachineGoneError", "MachineInfo",
    "MachineSession", "MachineStatus", "RetryPolicy", "SessionEvent", "SessionState",
    "SessionStateError", "StateChanged", "UploadCommitted", "UploadError", "UploadProgress",
    "UploadResult", "open_port",
]
