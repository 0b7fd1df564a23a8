"""CRC-16/CCITT-FALSE (check 0x29B1) and CRC-32C (check 0xE3069283), as fsw/src/link/crc.c.

crc32c() uses the `crc32c` package (C, SSE4.2 where present): a 32 KiB FRAME
packet costs about 6.5 ms in the pure-Python table loop, which is a third of
a 30 Hz slot. crc32c_table() is the table loop, kept as the independent
reference the tests compare the package with.
"""
import crc32c as _crc32c_pkg


def _t32():
    t = []
    for k in range(256):
        c = k
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        t.append(c)
    return t


def _t16():
    t = []
    for k in range(256):
        c = k << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x1021) & 0xFFFF if c & 0x8000 else (c << 1) & 0xFFFF
        t.append(c)
    return t


_T32 = _t32()
_T16 = _t16()


def crc32c(data, crc=0):
    """CRC-32C of data; pass a previous result as crc to continue."""
    return _crc32c_pkg.crc32c(bytes(data), crc)


def crc32c_table(data, crc=0):
    """crc32c() by the byte-wise table (slow; the reference of the tests)."""
    c = crc ^ 0xFFFFFFFF
    t = _T32
    for b in bytes(data):
        c = (c >> 8) ^ t[(c ^ b) & 0xFF]
    return c ^ 0xFFFFFFFF


def crc16(data, crc=0xFFFF):
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF)."""
    c = crc
    t = _T16
    for b in bytes(data):
        c = ((c << 8) & 0xFFFF) ^ t[((c >> 8) ^ b) & 0xFF]
    return c
