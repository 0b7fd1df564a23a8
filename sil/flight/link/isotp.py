"""ISO 15765-2 segmentation and reassembly, same rules as fsw/src/link/isotp.c (used for the
shared vectors and as a cross-check of can-isotp; the client uses can-isotp on the bus)."""
from .errors import LinkError, ERR_FRAMING, ERR_SEQUENCE, ERR_OVERFLOW
from .slcan import fd_round

PAD = 0xCC


def _pad(b, frame_len, fd):
    target = fd_round(len(b)) if fd else 8
    return bytes(b) + bytes([PAD]) * (target - len(b))


def segment(msg, frame_len=64, fd=True):
    """List of CAN payloads: SF, or FF + CFs (the sender's side, ignoring flow control)."""
    msg = bytes(msg)
    n = len(msg)
    if n <= 7:
        return [_pad(bytes([n]) + msg, frame_len, fd)]
    if frame_len > 8 and n <= frame_len - 2:
        return [_pad(bytes([0, n]) + msg, frame_len, fd)]
    if n <= 4095:
        ff = bytes([0x10 | (n >> 8), n & 0xFF])
    else:
        ff = bytes([0x10, 0]) + n.to_bytes(4, "big")
    take = frame_len - len(ff)
    out = [ff + msg[:take]]
    off, sn = take, 1
    while off < n:
        chunk = msg[off:off + frame_len - 1]
        out.append(_pad(bytes([0x20 | sn]) + chunk, frame_len, fd))
        off += len(chunk)
        sn = (sn + 1) & 0xF
    return out


def flow_control(status=0, bs=0, stmin=0, fd=True):
    return _pad(bytes([0x30 | status, bs, stmin]), 8, fd)


class Reassembler:
    """feed(payload) -> bytes when a message completes, else None; LinkError on protocol errors."""

    def __init__(self, max_len=65542):
        self.max_len = max_len
        self.active = False
        self.buf = bytearray()
        self.n = 0
        self.sn = 0
        self.fc_needed = False

    def feed(self, d):
        d = bytes(d)
        pci = d[0] >> 4
        self.fc_needed = False
        if pci == 0:
            n, off = d[0] & 0xF, 1
            if n == 0:
                if len(d) <= 8:
                    raise LinkError(ERR_FRAMING, "escape SF on a classic frame")
                n, off = d[1], 2
            if n == 0 or n + off > len(d):
                raise LinkError(ERR_FRAMING, "SF length")
            self.active = False
            return d[off:off + n]
        if pci == 1:
            n, off = ((d[0] & 0xF) << 8) | d[1], 2
            if n == 0:
                n, off = int.from_bytes(d[2:6], "big"), 6
            if n > self.max_len:
                self.active = False
                raise LinkError(ERR_OVERFLOW, "FF of %d bytes" % n)
            self.buf = bytearray(d[off:])
            self.n, self.sn, self.active, self.fc_needed = n, 1, True, True
            return None
        if pci == 2:
            if not self.active:
                raise LinkError(ERR_FRAMING, "CF while idle")
            if d[0] & 0xF != self.sn:
                self.active = False
                raise LinkError(ERR_SEQUENCE, "SN %d, expected %d" % (d[0] & 0xF, self.sn))
            self.sn = (self.sn + 1) & 0xF
            self.buf += d[1:1 + self.n - len(self.buf)]
            if len(self.buf) >= self.n:
                self.active = False
                return bytes(self.buf)
            return None
        if pci == 3:
            return None
        raise LinkError(ERR_FRAMING, "PCI %d" % pci)
