"""SLCAN lines as python-can 4.6's slcan interface writes and parses them (fsw/src/link/slcan.c)."""
from dataclasses import dataclass, field

from .errors import LinkError, ERR_FRAMING

FD_LEN = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]


def len_to_dlc(n):
    for k, v in enumerate(FD_LEN):
        if v >= n:
            return k
    raise ValueError(n)


def fd_round(n):
    return FD_LEN[len_to_dlc(n)]


@dataclass
class Frame:
    id: int
    data: bytes = b""
    ext: bool = False
    fd: bool = False
    brs: bool = False
    rtr: bool = False
    dlc: int = field(default=-1)


def encode(f):
    """One line including its trailing '\\r', as bytes."""
    idf = "%08X" % f.id if f.ext else "%03X" % f.id
    if f.rtr:
        return (("R" if f.ext else "r") + idf + "%d" % f.dlc + "\r").encode()
    if f.fd:
        c = ("B" if f.ext else "b") if f.brs else ("D" if f.ext else "d")
        if fd_round(len(f.data)) != len(f.data):
            raise ValueError("FD length %d" % len(f.data))
        return (c + idf + "%X" % len_to_dlc(len(f.data)) + bytes(f.data).hex().upper() + "\r").encode()
    c = "T" if f.ext else "t"
    if len(f.data) > 8:
        raise ValueError("classic length %d" % len(f.data))
    return (c + idf + "%d" % len(f.data) + bytes(f.data).hex().upper() + "\r").encode()


def decode(line):
    """Line without '\\r' -> Frame, or None for a command line; LinkError(FRAMING) when malformed."""
    s = line.decode("ascii", "replace") if isinstance(line, (bytes, bytearray)) else line
    if not s or s[0] not in "tTrRdDbB":
        return None
    c = s[0]
    ext = c in "TRDB"
    fd = c in "dDbB"
    n = 8 if ext else 3
    try:
        cid = int(s[1:1 + n], 16)
        dlc = int(s[1 + n], 16)
        if not fd and dlc > 8:
            raise ValueError
        ln = FD_LEN[dlc] if fd else min(dlc, 8)
        if c in "rR":
            if len(s) != 2 + n:
                raise ValueError
            return Frame(cid, b"", ext, False, False, True, dlc)
        hexs = s[2 + n:]
        if len(hexs) != 2 * ln:
            raise ValueError
        data = bytes.fromhex(hexs)
    except (ValueError, IndexError):
        raise LinkError(ERR_FRAMING, "bad slcan line %r" % s[:20]) from None
    return Frame(cid, data, ext, fd, c in "bB", False, dlc)
