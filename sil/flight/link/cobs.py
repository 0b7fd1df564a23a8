"""COBS with a 0x00 delimiter (fsw/src/link/cobs.c) and a stream deframer.

encode() runs the `cobs` package's C encoder (0.1 ms for a 48 KiB FRAME packet
against 2.8 ms for the Python loop, which is encode_reference(), kept as the
tests' reference). The two differ in one case: data whose last zero-free run is
a positive multiple of 254 bytes. The C flight encoder, like encode_reference,
then opens one more (empty) block, code 0x01; the package stops. encode() adds
that byte so the harness puts on the wire exactly what the flight encoder would.
"""
from cobs import cobs as _cobs_pkg

from .errors import LinkError, ERR_FRAMING, ERR_OVERFLOW


def encode(data):
    """COBS(data) without the delimiter, byte for byte as fsw/src/link/cobs.c."""
    data = bytes(data)
    out = _cobs_pkg.encode(data)
    tail = len(data) - (data.rfind(b"\x00") + 1)
    if tail > 0 and tail % 254 == 0:
        out += b"\x01"
    return out


def encode_reference(data):
    """COBS(data) by a Python loop (slow; the reference of the tests)."""
    out = bytearray()
    for chunk in bytes(data).split(b"\x00"):
        # each zero-separated chunk, split in runs of at most 254 bytes
        while len(chunk) >= 254:
            out.append(0xFF)
            out += chunk[:254]
            chunk = chunk[254:]
        out.append(len(chunk) + 1)
        out += chunk
    # a chunk of exactly 254 bytes before a zero / end is emitted as 0xFF + data, then code 1:
    # that matches the C encoder, which opens a new block after every 254 data bytes.
    return bytes(out)


def decode(enc):
    """Inverse of encode (input without delimiter); LinkError(FRAMING) on bad structure."""
    enc = bytes(enc)
    out = bytearray()
    i, n = 0, len(enc)
    while i < n:
        code = enc[i]
        if code == 0:
            raise LinkError(ERR_FRAMING, "zero in frame")
        blk = enc[i + 1:i + code]
        if len(blk) != code - 1 or 0 in blk:
            raise LinkError(ERR_FRAMING, "truncated block")
        out += blk
        i += code
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def frame(data):
    """One frame on the wire: COBS(data) + 0x00."""
    return encode(data) + b"\x00"


class Deframer:
    """Incremental: feed(bytes) -> list of decoded frames; bad frames are counted and skipped."""

    def __init__(self, max_len=65542 + 300):
        self.buf = bytearray()
        self.max_len = max_len
        self.errors = 0
        self.overflow = 0

    def feed(self, data):
        self.buf += data
        out = []
        while True:
            k = self.buf.find(b"\x00")
            if k < 0:
                if len(self.buf) > self.max_len:
                    self.overflow += 1
                    self.buf.clear()
                break
            enc = bytes(self.buf[:k])
            del self.buf[:k + 1]
            if not enc:
                continue
            try:
                out.append(decode(enc))
            except LinkError:
                self.errors += 1
        return out


__all__ = ["encode", "decode", "frame", "Deframer", "LinkError", "ERR_OVERFLOW"]
