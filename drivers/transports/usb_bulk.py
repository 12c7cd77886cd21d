"""USB transport through pyusb bulk endpoints (the machine's link box as a vendor-class device).

The backend is injectable: the simulator's backend in tests, libusb for hardware (from the
``libusb-package`` PyPI package when installed — extra ``[usb]`` — else the system libusb).
The first bulk OUT and bulk IN endpoints of the interface carry the byte stream.
"""

from __future__ import annotations

from typing import Any

import usb.core
import usb.util

from drivers.link.errors import LinkDisconnected, LinkError


def default_backend() -> Any:
    """libusb 1.0 backend for real hardware; LinkError with the fix if none is installed."""
    try:
        import libusb_package  # type: ignore[import-not-found]

        backend = libusb_package.get_libusb1_backend()
    except ImportError:
        import usb.backend.libusb1

        backend = usb.backend.libusb1.get_backend()
    if backend is None:
        raise LinkError("no libusb found for USB access; install it with "
                        "pip install 'knit-station[usb]' (libusb-package) or the OS package "
                        "libusb-1.0")
    return backend


class UsbTransport:
    """Adapts a configured ``usb.core.Device`` with a bulk OUT / IN endpoint pair."""

    def __init__(self, device: Any, ep_out: Any, ep_in: Any, interface: int = 0):
        self.device = device
        self.ep_out = ep_out
        self.ep_in = ep_in
        self.interface = interface
        self._packet = max(64, int(getattr(ep_in, "wMaxPacketSize", 64)))
        self._closed = False

    def _gone(self, exc: usb.core.USBError, what: str) -> LinkDisconnected:
        return LinkDisconnected(f"USB {what} failed: {exc} (device unplugged or reset?)")

    def write(self, data: bytes) -> None:
        if self._closed:
            raise LinkDisconnected("USB write on a closed transport")
        view = memoryview(data)
        try:
            while view:
                n = self.ep_out.write(bytes(view[:16384]), timeout=5000)
                view = view[n:]
        except usb.core.USBTimeoutError as exc:
            raise LinkDisconnected(f"USB write timed out: {exc}") from exc
        except usb.core.USBError as exc:
            raise self._gone(exc, "write") from exc

    def read(self, max_bytes: int, timeout: float) -> bytes:
        if self._closed:
            raise LinkDisconnected("USB read on a closed transport")
        size = max(self._packet, max_bytes - max_bytes % self._packet)
        try:
            data = self.ep_in.read(size, timeout=max(1, int(timeout * 1000)))
        except usb.core.USBTimeoutError:
            return b""
        except usb.core.USBError as exc:
            raise self._gone(exc, "read") from exc
        return bytes(data)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            usb.util.release_interface(self.device, self.interface)
        except usb.core.USBError:
            pass
        usb.util.dispose_resources(self.device)


def open_usb(vid: int, pid: int, *, backend: Any = None, serial_number: str | None = None,
             interface: int = 0) -> UsbTransport:
    """Find the device by vendor / product id and open its bulk endpoints as a ``Transport``."""
    backend = default_backend() if backend is None else backend
    match = {} if serial_number is None else {"custom_match":
                                              lambda d: d.serial_number == serial_number}
    device = usb.core.find(idVendor=vid, idProduct=pid, backend=backend, **match)
    if device is None:
        raise LinkDisconnected(f"no USB device {vid:04x}:{pid:04x} found; check the cable and "
                               f"that the machine's link box is powered")
    try:
        device.set_configuration()
        intf = device.get_active_configuration()[(interface, 0)]
        usb.util.claim_interface(device, interface)
    except usb.core.USBError as exc:
        raise LinkDisconnected(f"cannot open USB device {vid:04x}:{pid:04x}: {exc}") from exc

    def bulk(direction: int) -> Any:
        return usb.util.find_descriptor(
            intf, custom_match=lambda e: usb.util.endpoint_type(e.bmAttributes)
            == usb.util.ENDPOINT_TYPE_BULK and usb.util.endpoint_direction(e.bEndpointAddress)
            == direction)

    ep_out, ep_in = bulk(usb.util.ENDPOINT_OUT), bulk(usb.util.ENDPOINT_IN)
    if ep_out is None or ep_in is None:
        raise LinkError(f"USB device {vid:04x}:{pid:04x} has no bulk IN/OUT endpoint pair on "
                        f"interface {interface}; is it the knitting machine's link box?")
    return UsbTransport(device, ep_out, ep_in, interface)
