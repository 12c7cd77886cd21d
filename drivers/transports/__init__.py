"""Transports adapted to ``drivers.link.transport.Transport``: serial (pyserial, any device path
or URL incl. ``socket://`` and the in-process ``knitsim://``), USB bulk (pyusb, injectable
backend), and the USB memory stick (file export, not a stream)."""
