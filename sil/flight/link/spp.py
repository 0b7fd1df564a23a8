"""CCSDS Space Packet primary header + CRC-32C error control field (fsw/src/link/spp.c)."""
import struct
from dataclasses import dataclass

from .crc import crc32c
from .errors import LinkError, ERR_LENGTH, ERR_CRC, ERR_VERSION

HDR_LEN = 6
CRC_LEN = 4
MAX_DATA = 65536
MAX_PACKET = HDR_LEN + MAX_DATA
MAX_BODY = MAX_DATA - CRC_LEN
TYPE_TM = 0
TYPE_TC = 1
SEQ_MOD = 16384


@dataclass
class Header:
    version: int
    type: int
    sec_hdr: int
    apid: int
    seq_flags: int
    seq_count: int
    data_len: int


def encode(ptype, apid, seq, body=b""):
    body = bytes(body)
    if len(body) > MAX_BODY:
        raise LinkError(ERR_LENGTH, "body of %d bytes" % len(body))
    w0 = (ptype & 1) << 12 | (apid & 0x7FF)
    w1 = 3 << 14 | (seq % SEQ_MOD)
    hdr = struct.pack(">HHH", w0, w1, len(body) + CRC_LEN - 1)
    pkt = hdr + body
    return pkt + struct.pack(">I", crc32c(pkt))


def parse_header(pkt):
    w0, w1, ln = struct.unpack_from(">HHH", pkt, 0)
    return Header(w0 >> 13, (w0 >> 12) & 1, (w0 >> 11) & 1, w0 & 0x7FF, w1 >> 14, w1 & 0x3FFF, ln + 1)


def decode(pkt):
    """(Header, body) or LinkError in the C order: length, CRC, version/flags."""
    pkt = bytes(pkt)
    if len(pkt) < HDR_LEN + CRC_LEN:
        raise LinkError(ERR_LENGTH, "packet of %d bytes" % len(pkt))
    h = parse_header(pkt)
    if len(pkt) != HDR_LEN + h.data_len:
        raise LinkError(ERR_LENGTH, "length field %d, packet %d" % (h.data_len, len(pkt)))
    if crc32c(pkt[:-CRC_LEN]) != struct.unpack(">I", pkt[-CRC_LEN:])[0]:
        raise LinkError(ERR_CRC)
    if h.version != 0 or h.sec_hdr != 0 or h.seq_flags != 3:
        raise LinkError(ERR_VERSION)
    return h, pkt[HDR_LEN:-CRC_LEN]
