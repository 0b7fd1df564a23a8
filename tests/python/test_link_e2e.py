"""End to end with the real build/host/hda_fsw over the serial link (COBS) and the CAN link
(SLCAN + ISO-TP over CAN FD) on a small analytic scene: the two links give bit-identical poses,
DEM, confidence, classification and safe maps and sites; every kind of bad packet is rejected,
counted in the status telemetry, and the next good packet is served."""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import link_scene  # noqa: E402
from sil.link import cobs, msg, spp  # noqa: E402
from sil.link.client import DEFAULT_EXE, FswClient, CAN_ID_TC  # noqa: E402
from sil.link.errors import ERR_CRC, ERR_LENGTH, ERR_APID, ERR_OVERFLOW, ERR_FRAMING  # noqa: E402

pytestmark = pytest.mark.skipif(not DEFAULT_EXE.exists(), reason="hda_fsw not built")


@pytest.fixture(scope="module")
def runs():
    out = {}
    for link in ("serial", "can"):
        with FswClient(link=link, timeout=20) as c:
            poses, sites, maps = link_scene.run(c)
            out[link] = dict(poses=poses, sites=sites, maps=maps, status=c.status(), rejects=list(c.rejects))
    return out


def test_scene_served(runs):
    r = runs["serial"]
    assert [p["status"] for p in r["poses"]] == [0] * 6
    assert all(p["px_used"] > 0 for p in r["poses"])
    dem = r["maps"]["dem"]
    assert dem.shape == (128, 128) and dem.dtype == np.float32
    assert np.isfinite(dem).sum() > 0.5 * dem.size
    cls = r["maps"]["class"]
    # the box rock (x 1.5..2.5, y 0.5..1.5 -> cols 79..88, rows 69..78) is classified as a hazard
    assert (cls[69:79, 79:89] & 0x01).any()
    assert r["sites"]["n_sites"] >= 1
    s0 = r["sites"]["sites"][0]
    x0, x1, y0, y1, _ = link_scene.ROCK
    assert not (x0 - 1.0 <= s0["x"] <= x1 + 1.0 and y0 - 1.0 <= s0["y"] <= y1 + 1.0)
    assert r["status"]["counters"]["rej_crc"] == 0 and r["rejects"] == []


def test_links_bit_identical(runs):
    a, b = runs["serial"], runs["can"]
    for m in a["maps"]:
        assert a["maps"][m].tobytes() == b["maps"][m].tobytes(), m
    assert a["sites"] == b["sites"]
    for p, q in zip(a["poses"], b["poses"]):
        assert p["pose"] == q["pose"] and p["cells_hit"] == q["cells_hit"]
    assert runs["can"]["status"]["counters"]["can_frames"] > 0


def _expect_rejected(c, send_bad, counter, reason):
    before = c.status()["counters"]
    c.drain()
    send_bad()
    rej = c.wait_reject()
    reasons = reason if isinstance(reason, tuple) else (reason,)
    assert rej["reason"] in reasons, rej
    after = c.status()["counters"]  # the next good packet is served
    if counter is not None:
        assert after[counter] == before[counter] + 1
    rej_keys = [k for k in msg.COUNTERS if k.startswith("rej_")]
    assert sum(after[k] for k in rej_keys) == sum(before[k] for k in rej_keys) + 1


def _bad_packets(c):
    good = c.packet(msg.STATUS_REQUEST)
    corrupt = bytearray(good)
    corrupt[3] ^= 0x40  # a sequence-count bit of the header
    wrong_crc = bytearray(good)
    wrong_crc[-1] ^= 0xFF
    truncated = c.packet(msg.RUN_HAA, msg.encode_haa(link_scene.HAA))[:-20]
    unknown = c.packet(0x155)
    oversize = bytearray(c.packet(msg.RESET, msg.encode_reset()))
    oversize[4:6] = (60000).to_bytes(2, "big")  # length field far beyond the bytes present
    return dict(corrupt=bytes(corrupt), wrong_crc=bytes(wrong_crc), truncated=truncated, unknown=unknown,
                oversize=bytes(oversize))


@pytest.mark.parametrize("link", ["serial", "can"])
def test_bad_packets_rejected_and_counted(link):
    with FswClient(link=link, timeout=10) as c:
        c.configure(link_scene.CONFIG)
        bad = _bad_packets(c)
        _expect_rejected(c, lambda: c.send_packet(bad["corrupt"]), "rej_crc", ERR_CRC)
        _expect_rejected(c, lambda: c.send_packet(bad["wrong_crc"]), "rej_crc", ERR_CRC)
        _expect_rejected(c, lambda: c.send_packet(bad["truncated"]), "rej_length", ERR_LENGTH)
        _expect_rejected(c, lambda: c.send_packet(bad["unknown"]), "rej_apid", ERR_APID)
        _expect_rejected(c, lambda: c.send_packet(bad["oversize"]), "rej_length", ERR_LENGTH)
        if link == "serial":
            # a corrupted byte on the wire (inside the COBS frame), and a frame longer than any packet
            wire = bytearray(cobs.frame(c.packet(msg.STATUS_REQUEST)))
            wire[5] = wire[5] ^ 0x01 if wire[5] ^ 0x01 else 0x7F
            # (CRC when it hits a data byte, framing / length when it hits a COBS code byte)
            _expect_rejected(c, lambda: c.tr.write(bytes(wire)), None, (ERR_CRC, ERR_FRAMING, ERR_LENGTH))
            _expect_rejected(c, lambda: c.tr.write(b"\x41" * (spp.MAX_PACKET + 400) + b"\x00"), "rej_overflow",
                             ERR_OVERFLOW)
        else:
            # an ISO-TP first frame announcing more than the largest packet (escape FF, 100000 bytes)
            ff = bytes([0x10, 0x00]) + (100000).to_bytes(4, "big") + bytes(58)
            _expect_rejected(c, lambda: c.tr.send_frame(CAN_ID_TC, ff), "rej_overflow", ERR_OVERFLOW)
        st = c.status()
        assert st["last_error"] < 0
        # still fully working after all that
        pose = c.push_frame(1, 0.1, link_scene.render(0.0, 0.0), dict(t=(0, 0, link_scene.ALT), q=link_scene.Q_NADIR))
        assert pose["status"] == 0 and pose["px_used"] > 0
