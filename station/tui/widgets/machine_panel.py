"""Machine panel: link state, port, model, who drives it, and a loud mark when simulated."""

from __future__ import annotations

from textual.widgets import Static

from station.tui.snapshot import Snapshot


class SimulationBanner(Static):
    """Shown only while the machine is the bundled simulator, so nobody mistakes it."""

    DEFAULT_CSS = """
    SimulationBanner { background: $warning; color: $text; text-style: bold;
                       content-align: center middle; height: 1; width: 100%; }
    SimulationBanner.-hidden { display: none; }
    """

    def show(self, simulated: bool) -> None:
        self.set_class(not simulated, "-hidden")
        self.update("SIMULATION - the bundled software machine, nothing is knitted for real")


class MachinePanel(Static):
    DEFAULT_CSS = "MachinePanel { border: round $accent; padding: 0 1; height: auto; }"

    def on_mount(self) -> None:
        self.border_title = "Machine"

    def show(self, snap: Snapshot, port: str, worker_error: str = "") -> None:
        link = snap.link
        if snap.worker_pid is None:
            worker = f"CRASHED - {worker_error}" if worker_error else \
                "no worker running (start one: w, or `knit-station worker`)"
            state = "not connected"
        else:
            worker = f"worker pid {snap.worker_pid}: {snap.status.get('stage', '?')}"
            state = link.get("state", "not connected yet")
            if state in ("paused", "fault"):
                state = state.upper()  # the states an operator must see from a distance
        queue = f"PAUSED - {snap.pause_reason}" if snap.paused else "running"
        lines = [
            f"link     {state}",
            f"port     {link.get('port') or port}",
        ]
        if link.get("model"):
            lines.append(f"machine  {link['model']}  firmware {link.get('firmware', '?')}")
        lines += [f"worker   {worker}", f"queue    {queue}"]
        ahead = snap.status.get("plan_ahead") if snap.worker_pid is not None else None
        if ahead:  # the worker plans the next job while this one knits
            job, frac = ahead.get("job") or {}, ahead.get("fraction")
            pct = "" if frac is None else f" {100 * frac:.0f}%"
            lines.append(f"next     planning job {job.get('id', '?')} {job.get('name', '')}: "
                         f"{ahead.get('plan_stage', '')}{pct}")
        self.update("\n".join(lines))
