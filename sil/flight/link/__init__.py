"""Harness side of the hda link layer (docs/icd.md): CRC, CCSDS space packets,
COBS, ISO-TP, SLCAN, message codecs matching fsw/src/link, and FswClient,
which runs build/host/hda_fsw over a pseudo-terminal (serial or CAN)."""
from .errors import LinkError, STATUS, status_name  # noqa: F401
