"""A buffered SLCAN reader for python-can's slcan interface.

python-can 4.6's `slcanBus._read` takes the port's bytes one `read(1)` call at a time and tests each
one; over the pseudo-terminal that is most of the CAN link's time (a 1024 x 1024 DEM comes down as
about 9 MB of SLCAN text: 271 s for the default scenario's map downlink). `FastSlcanBus` reads what the
port holds in one call and cuts the lines out of its buffer with `bytes.find`. Everything else (the
line parsing into `can.Message`, the writes, open/close) is python-can's own, so the frames are the
same ones."""
import serial
from can.interfaces.slcan import slcanBus

_READ_MAX = 1 << 16


class FastSlcanBus(slcanBus):
    """slcanBus whose `_read` returns the next line ending in CR (OK) or BEL (error), as python-can's
    does, but reads the port in blocks."""

    def _read(self, timeout):
        buf = self._buffer
        tmo = serial.Timeout(timeout)
        port = self.serialPortOrig
        while True:
            cut = _line_end(buf)
            if cut >= 0:
                line = buf[:cut + 1].decode()
                del buf[:cut + 1]
                return line
            # block for at least one byte (up to the timeout), then take everything the port has
            port.timeout = None if tmo.is_infinite else max(0.0, tmo.time_left())
            first = port.read(1)
            if not first:
                return None
            buf.extend(first)
            waiting = port.in_waiting
            if waiting:
                buf.extend(port.read(min(waiting, _READ_MAX)))
            if tmo.expired() and _line_end(buf) < 0:
                return None


def _line_end(buf):
    """Index of the first CR or BEL in buf, or -1."""
    cr = buf.find(b"\r")
    bel = buf.find(b"\a")
    if cr < 0:
        return bel
    if bel < 0:
        return cr
    return min(cr, bel)
