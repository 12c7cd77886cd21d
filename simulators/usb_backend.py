"""A pyusb backend (``usb.backend.IBackend``) with one simulated vendor-class device whose bulk
endpoints are a byte stream to the device application.

Pass it as ``drivers.transports.usb_bulk.open_usb(vid, pid, backend=SimUsbBackend(on_connect))``.
Every ``open_device`` makes a fresh in-memory pair and hands the device end to ``on_connect``
(the device loop: first call creates its link, later ones reattach it); closing the device on the
host side closes that pair. ``unplug()`` makes every transfer fail like a pulled cable
(``USBError`` errno ENODEV) until ``plug()``.
"""

from __future__ import annotations

import errno
from collections.abc import Callable
from dataclasses import dataclass, field

import usb.backend
import usb.core

from drivers.link.errors import LinkDisconnected
from drivers.link.transport import PipeTransport, Transport, transport_pair

EP_OUT = 0x01
EP_IN = 0x81
PACKET = 512


@dataclass
class _Desc:
    """A descriptor record: pyusb reads attributes by name."""

    values: dict = field(default_factory=dict)

    def __getattr__(self, name: str):
        try:
            return self.values[name]
        except KeyError as exc:
            raise AttributeError(name) from exc


class SimUsbBackend(usb.backend.IBackend):
    def __init__(self, on_connect: Callable[[Transport], None], vid: int = 0x1209,
                 pid: int = 0x4B53):
        self.on_connect = on_connect
        self.vid, self.pid = vid, pid
        self.plugged = True
        self._pipe: PipeTransport | None = None
        self._config = 1

    # --- enumeration and descriptors
    def enumerate_devices(self):
        return ["sim0"] if self.plugged else []

    def get_device_descriptor(self, dev):
        return _Desc(dict(bLength=18, bDescriptorType=1, bcdUSB=0x0200, bDeviceClass=0xFF,
                          bDeviceSubClass=0, bDeviceProtocol=0, bMaxPacketSize0=64,
                          idVendor=self.vid, idProduct=self.pid, bcdDevice=0x0100,
                          iManufacturer=0, iProduct=0, iSerialNumber=0, bNumConfigurations=1,
                          address=1, bus=1, port_number=1, port_numbers=(1,), speed=3))

    def get_configuration_descriptor(self, dev, config):
        if config != 0:
            raise IndexError(config)
        return _Desc(dict(bLength=9, bDescriptorType=2, wTotalLength=32, bNumInterfaces=1,
                          bConfigurationValue=1, iConfiguration=0, bmAttributes=0x80,
                          bMaxPower=50, extra_descriptors=[]))

    def get_interface_descriptor(self, dev, intf, alt, config):
        if (intf, alt, config) != (0, 0, 0):
            raise IndexError((intf, alt, config))
        return _Desc(dict(bLength=9, bDescriptorType=4, bInterfaceNumber=0,
                          bAlternateSetting=0, bNumEndpoints=2, bInterfaceClass=0xFF,
                          bInterfaceSubClass=0, bInterfaceProtocol=0, iInterface=0,
                          extra_descriptors=[]))

    def get_endpoint_descriptor(self, dev, ep, intf, alt, config):
        if (intf, alt, config) != (0, 0, 0) or ep not in (0, 1):
            raise IndexError((ep, intf, alt, config))
        return _Desc(dict(bLength=7, bDescriptorType=5, bEndpointAddress=(EP_OUT, EP_IN)[ep],
                          bmAttributes=0x02, wMaxPacketSize=PACKET, bInterval=0, bRefresh=0,
                          bSynchAddress=0, extra_descriptors=[]))

    # --- handles and configuration
    def open_device(self, dev):
        self._check()
        if self._pipe is not None:
            self._pipe.close()  # a new host session replaces the old one
        host, device = transport_pair()
        self._pipe = host
        self.on_connect(device)
        return "handle0"

    def close_device(self, dev_handle):
        if self._pipe is not None:
            self._pipe.close()
            self._pipe = None

    def set_configuration(self, dev_handle, config_value):
        self._config = config_value

    def get_configuration(self, dev_handle):
        return self._config

    def claim_interface(self, dev_handle, intf):
        self._check()

    def release_interface(self, dev_handle, intf):
        pass

    # --- transfers
    def bulk_write(self, dev_handle, ep, intf, data, timeout):
        self._check()
        if ep != EP_OUT or self._pipe is None:
            raise usb.core.USBError("no such endpoint", error_code=-9, errno=errno.EPIPE)
        try:
            self._pipe.write(bytes(data))
        except LinkDisconnected as exc:
            raise usb.core.USBError("device gone", error_code=-4, errno=errno.ENODEV) from exc
        return len(data)

    def bulk_read(self, dev_handle, ep, intf, buff, timeout):
        self._check()
        if ep != EP_IN or self._pipe is None:
            raise usb.core.USBError("no such endpoint", error_code=-9, errno=errno.EPIPE)
        try:
            data = self._pipe.read(len(buff), timeout / 1000.0)
        except LinkDisconnected as exc:
            raise usb.core.USBError("device gone", error_code=-4, errno=errno.ENODEV) from exc
        if not data:
            raise usb.core.USBTimeoutError("timeout", error_code=-7, errno=errno.ETIMEDOUT)
        buff[:len(data)] = type(buff)("B", data) if hasattr(buff, "typecode") else data
        return len(data)

    # --- faults
    def unplug(self) -> None:
        self.plugged = False
        if self._pipe is not None:
            self._pipe.close()

    def plug(self) -> None:
        self.plugged = True

    def _check(self) -> None:
        if not self.plugged:
            raise usb.core.USBError("no device", error_code=-4, errno=errno.ENODEV)
