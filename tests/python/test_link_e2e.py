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
from sil.flight.link import cobs, msg, spp  # noqa: E402
from sil.flight.link.client import DEFAULT_EXE, FswClient, CAN_ID_TC  # noqa: E402
from sil.flight.link.errors import ERR_CRC, ERR_LENGTH, ERR_APID, ERR_OVERFLOW, ERR_FRAMING  # noqa: E402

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
    # the operating point in the SITES header: h_tol_psf 0 applies the criteria as given
    op = {k: r["sites"][k] for k in msg.SITES_OP_NAMES}
    assert op == dict(h_tol_used_m=link_scene.HAA["h_tol_m"], margin_used_m=0.0,
                      slope_tol_used_rad=msg.haa_default()["slope_tol_rad"], p_detect=0.0, ref_peak_m=0.0,
                      sigma_dem_m=0.0, sigma_dem_p50_m=0.0, sigma_slope_rad=0.0, op_met=0)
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


def _collect_until_acks(c, want):
    """Telemetry until an ACK has come for every (apid, seq) in want (event-driven: the client's
    scaled timeout only bounds a failure). Returns [(apid, body dict or None)] in arrival order."""
    import time
    from sil.flight.link.client import scaled
    got, seen = [], set()
    deadline = time.monotonic() + scaled(60.0)
    while not want <= seen:
        assert time.monotonic() < deadline, "no ACK for %s" % sorted(want - seen)
        try:
            a, _, body = c.rx.get(timeout=0.5)
        except Exception:  # noqa: BLE001 - queue.Empty
            continue
        if a == msg.ACK:
            ack = msg.decode_ack(body)
            seen.add((ack["apid"], ack["seq"]))
            got.append((a, ack))
        elif a == msg.MAP_TILE:
            got.append((a, msg.decode_map_tile(body)))
        else:
            got.append((a, None))
    return got


@pytest.mark.parametrize("link", ["serial", "can"])
def test_command_mid_download_one_ack_each(link):
    """A MAP_REQUEST for all tiles and a RESET sent back to back: each gets exactly one ACK, whichever
    arrives first at the FSW; the tiles before the download's ACK are its own (ICD 4.5). Over CAN at
    256 x 256 the RESET lands mid-stream (ACK HDA_ERR_ABORTED), over serial the map is usually out
    before the RESET is read (ACK HDA_OK): both are correct, the test accepts either."""
    grid = 256
    cfg = dict(link_scene.CONFIG, grid=dict(x0=-12.8, y0=-12.8, cell=0.1, rows=grid, cols=grid))
    with FswClient(link=link, timeout=20) as c:
        c.configure(cfg)
        dem = np.tile(np.arange(grid, dtype=np.float32)[:, None] * 0.01, (1, grid))
        c.load_dem(dem)
        c.drain()
        s_map, s_rst = c.seq, (c.seq + 1) % spp.SEQ_MOD
        c.send_packet(c.packet(msg.MAP_REQUEST, msg.encode_map_request(msg.MAP_NAMES["dem"], msg.ALL_TILES, 0)))
        c.send_packet(c.packet(msg.RESET, msg.encode_reset()))
        got = _collect_until_acks(c, {(msg.MAP_REQUEST, s_map), (msg.RESET, s_rst)})
        st = c.status()  # anything still queued has come out before the STATUS
        acks = [b for a, b in got if a == msg.ACK]
        assert len([b for b in acks if (b["apid"], b["seq"]) == (msg.MAP_REQUEST, s_map)]) == 1
        assert len([b for b in acks if (b["apid"], b["seq"]) == (msg.RESET, s_rst)]) == 1
        i_ack = next(i for i, (a, b) in enumerate(got) if a == msg.ACK and b["seq"] == s_map)
        dl_ack = got[i_ack][1]
        tiles = [b for a, b in got[:i_ack] if a == msg.MAP_TILE]
        assert dl_ack["status"] in (0, -91), dl_ack  # HDA_OK or HDA_ERR_ABORTED
        assert len(tiles) == (tiles[0]["n_tiles"] if dl_ack["status"] == 0 else dl_ack["info"])
        for k, t in enumerate(tiles):
            assert (t["tile"], t["row0"], t["nrows"], t["n_tiles"]) == (k, 16 * k, 16, 16)
        assert [b for a, b in got if a == msg.ACK and b["seq"] == s_rst][0]["status"] == 0
        assert st["state"] == 1 and st["counters"]["tx_drops"] == 0


def test_bogus_frame_does_not_wedge_the_map():
    """Issue 16: a frame with time tag 1e300 s or number 2^32 - 1 is refused (outside the plausibility
    window, ICD 4.2) and the normal stream goes on."""
    prior = dict(t=(0, 0, link_scene.ALT), q=link_scene.Q_NADIR)
    img = link_scene.render(0.0, 0.0)
    with FswClient(link="serial", timeout=20) as c:
        c.configure(link_scene.CONFIG)
        assert c.push_frame(1, 0.1, img, prior)["status"] == 0
        assert c.push_frame(2, 1e300, img, prior)["status"] == -42  # HDA_ERR_FRAME_ORDER
        assert c.push_frame(0xFFFFFFFF, 0.2, img, prior)["status"] == -42
        assert c.push_frame(2, 0.2, img, prior)["status"] == 0
        assert c.status()["frames"] == 2


def test_serial_reader_ended_by_close():
    """After close() the serial reader thread has ended (it reads its own duplicate of the pty fd and
    closes it): a reader that outlived its client read the next client's pty once os.openpty() reused
    the fd number, and stole that client's first telemetry (the CAN fixture above, under load)."""
    with FswClient(link="serial", timeout=20) as c:
        assert c.status()["state"] == 0
        tr = c.tr
        assert tr.fd not in (c.master, c.slave)
    assert not tr.thread.is_alive()
