"""The adapter of each link behind the flight interface (sil/flight/interface.py)."""
from __future__ import annotations

from .inproc import InprocFlight
from .interface import Flight
from .link.client import FswClient
from .pil import PilClient

LINKS = ("inproc", "serial", "can", "pil")


def open_flight(link: str, exe=None) -> Flight:
    """'inproc' (the library in this process), 'serial' or 'can' (hda_fsw on a pseudo-terminal; exe: another
    build of it) or 'pil' (the bare-metal image under qemu over the serial link, sil/flight/pil.py)."""
    if link == "inproc":
        return InprocFlight()
    if link == "pil":
        return PilClient()
    if link in ("serial", "can"):
        return FswClient(link=link, exe=exe)
    raise ValueError(f"link must be one of {', '.join(LINKS)}")
