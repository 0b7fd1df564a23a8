"""The range quantisation of the frame interface (docs/icd.md, FRAME): every adapter sends a frame's
ranges as the link carries them, 16-bit counts of a power-of-two multiple of 1 mm, and the flight
software works on the floats it decodes from them. The links encode the counts
(sil/flight/link/client.py); the in-process adapter hands the library those decoded floats
(sil/flight/inproc.py), so every adapter gives the same maps bit for bit."""
from __future__ import annotations

import numpy as np

from .link import msg


def default_scale(ranges_m, fmt=msg.RANGE_U16):
    """Smallest 1 mm * 2^k that holds the largest finite range in the format's counts."""
    r = np.asarray(ranges_m, dtype=np.float64)
    fin = r[np.isfinite(r)]
    top = float(fin.max()) if fin.size else 1.0
    cmax = 65535 if fmt == msg.RANGE_U16 else 0xFFFFFFFF
    s = 1e-3
    while top / s > cmax:
        s *= 2.0
    return s


def wire_ranges(ranges_m, fmt=msg.RANGE_U16):
    """(counts, scale, floats): the counts and scale a frame carries, and the float32 ranges the flight
    software decodes from them."""
    scale = default_scale(ranges_m, fmt)
    counts = msg.quantise(ranges_m, scale, fmt)
    return counts, scale, msg.counts_to_float(counts, scale)


def as_decoded(ranges_m, fmt=msg.RANGE_U16, scale=None) -> np.ndarray:
    """The float32 ranges the flight software works on when ranges_m is sent in fmt: the decoded counts
    (scale: default_scale unless given), or for RANGE_F32 the floats as they are."""
    if fmt == msg.RANGE_F32:
        return np.ascontiguousarray(ranges_m, dtype=np.float32)
    s = default_scale(ranges_m, fmt) if scale is None else scale
    return msg.counts_to_float(msg.quantise(ranges_m, s, fmt), s)
