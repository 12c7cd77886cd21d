"""The Textual operator UI (``knit-station`` with no arguments, or ``knit-station ui``).

``app`` is thin (modes, global keys, the queue poll); ``screens/`` holds one screen per task
(machine, queue, planner, log) and the modal dialogs; ``widgets/`` the panels they share;
``snapshot`` is the UI-free read of the queue database the screens draw from. The UI talks to
the worker only through the queue database (which is how an external ``knit-station worker``
and the TUI share one machine), or starts an embedded worker in a thread.
"""
