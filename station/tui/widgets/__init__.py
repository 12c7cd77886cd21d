"""Panels shared by the screens; each draws from a ``Snapshot`` passed to ``show``."""
