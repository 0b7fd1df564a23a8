"""Python link codecs against the shared vectors (also checked by the CMocka tests) and
against python-can's own slcan line format."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "vectors"))

from sil.flight.link import cobs, crc, isotp, msg, slcan, spp  # noqa: E402
from sil.flight.link.errors import LinkError, ERR_CRC, ERR_LENGTH, ERR_FRAMING, ERR_SEQUENCE  # noqa: E402
import gen_link_vectors  # noqa: E402

VEC = json.loads((ROOT / "tests" / "vectors" / "link_vectors.json").read_text())


def test_vectors_are_current():
    assert gen_link_vectors.build() == VEC, "run tests/vectors/gen_link_vectors.py"


def test_crc_check_values():
    assert crc.crc16(b"123456789") == 0x29B1
    assert crc.crc32c(b"123456789") == 0xE3069283
    for v in VEC["crc"]:
        d = bytes.fromhex(v["data"])
        assert crc.crc16(d) == v["crc16"] and crc.crc32c(d) == v["crc32c"]
        assert crc.crc32c(d[500:], crc.crc32c(d[:500])) == v["crc32c"]
        assert crc.crc32c_table(d) == v["crc32c"]


def test_crc32c_package_matches_table_reference():
    rng = np.random.default_rng(7)
    for n in (0, 1, 7, 64, 255, 4096, 32768):
        d = rng.integers(0, 256, n).astype(np.uint8).tobytes()
        assert crc.crc32c(d) == crc.crc32c_table(d)
        assert crc.crc32c(d, 0x12345678) == crc.crc32c_table(d, 0x12345678)


def test_cobs_vectors_and_random():
    for v in VEC["cobs"]:
        d, e = bytes.fromhex(v["data"]), bytes.fromhex(v["enc"])
        assert cobs.encode(d) == e and cobs.decode(e) == d and 0 not in e
    rng = np.random.default_rng(5)
    for n in [1, 253, 254, 255, 508, 509, 3000]:
        d = bytes(rng.integers(0, 3, n, dtype=np.uint8))
        assert cobs.decode(cobs.encode(d)) == d


def test_cobs_package_encoder_matches_reference():
    """The fast encoder against the Python loop (which the C vectors pin), with the runs of
    exactly k * 254 non-zero bytes at the end where the package alone would differ."""
    rng = np.random.default_rng(11)
    cases = [b"", b"\x00", bytes([1]) * 254, bytes([1]) * 508, b"\x00" + bytes([7]) * 254,
             bytes([3]) * 254 + b"\x00", bytes([1]) * 253, bytes([1]) * 255]
    for n in list(range(0, 700, 3)) + [32768, 49240]:
        for p_zero in (0.0, 0.004, 0.3):
            d = rng.integers(1, 256, n).astype(np.uint8)
            d[rng.random(n) < p_zero] = 0
            cases.append(d.tobytes())
    for d in cases:
        assert cobs.encode(d) == cobs.encode_reference(d), len(d)


def test_cobs_deframer_resyncs():
    good = [b"\x01\x02\x00\x03", b"hello", bytes(300)]
    stream = b"\x00" + cobs.frame(good[0]) + b"\x05\x01\x02\x00" + cobs.frame(good[1]) + cobs.frame(good[2])
    df = cobs.Deframer()
    out = []
    for k in range(0, len(stream), 7):
        out += df.feed(stream[k:k + 7])
    assert out == good and df.errors == 1


def test_spp_vectors_and_errors():
    for v in VEC["spp"]:
        pkt = bytes.fromhex(v["pkt"])
        assert spp.encode(v["type"], v["apid"], v["seq"], bytes.fromhex(v["body"])) == pkt
        h, body = spp.decode(pkt)
        assert (h.apid, h.seq_count, h.type, body.hex()) == (v["apid"], v["seq"], v["type"], v["body"])
    pkt = bytearray(spp.encode(1, msg.FRAME, 3, b"abcdef"))
    with pytest.raises(LinkError) as e:
        spp.decode(pkt[:-1])
    assert e.value.code == ERR_LENGTH
    pkt[8] ^= 1
    with pytest.raises(LinkError) as e:
        spp.decode(pkt)
    assert e.value.code == ERR_CRC


def test_slcan_vectors():
    for v in VEC["slcan"]:
        f = slcan.Frame(v["id"], bytes.fromhex(v["data"]), bool(v["ext"]), bool(v["fd"]), bool(v["brs"]))
        assert slcan.encode(f).decode() == v["line"]
        g = slcan.decode(v["line"][:-1])
        assert (g.id, g.data, g.ext, g.fd, g.brs) == (f.id, f.data, f.ext, f.fd, f.brs)
    assert slcan.decode("O") is None
    with pytest.raises(LinkError) as e:
        slcan.decode("t1232AA")
    assert e.value.code == ERR_FRAMING


def test_slcan_matches_python_can():
    """python-can's slcan bus on a pyserial loop:// port: its lines are ours and it parses ours."""
    can = pytest.importorskip("can")
    bus = can.Bus(interface="slcan", channel="loop://", sleep_after_open=0)
    try:
        bus.serialPortOrig.reset_input_buffer()
        cases = [can.Message(arbitration_id=0x6A0, data=bytes(range(64)), is_fd=True, bitrate_switch=True,
                             is_extended_id=False),
                 can.Message(arbitration_id=0x6A8, data=bytes(range(12)), is_fd=True, is_extended_id=False),
                 can.Message(arbitration_id=0x123, data=b"\x01\x02\x03", is_extended_id=False),
                 can.Message(arbitration_id=0x1ABCDEF0, data=b"\xff" * 8, is_extended_id=True)]
        for m in cases:
            bus.send(m)
            line = bus.serialPortOrig.read_until(b"\r", 300)  # a whole line, however slow the machine
            ours = slcan.encode(slcan.Frame(m.arbitration_id, bytes(m.data), m.is_extended_id, m.is_fd,
                                            m.bitrate_switch))
            assert line == ours
            bus.serialPortOrig.write(ours)
            got = bus.recv(1.0)
            assert got.arbitration_id == m.arbitration_id and bytes(got.data) == bytes(m.data)
            assert got.is_fd == m.is_fd and got.bitrate_switch == m.bitrate_switch
    finally:
        bus.shutdown()


def test_isotp_vectors_and_errors():
    for v in VEC["isotp"]:
        m = bytes.fromhex(v["msg"])
        frames = [bytes.fromhex(x) for x in v["frames"]]
        assert isotp.segment(m, v["frame_len"], bool(v["fd"])) == frames
        r = isotp.Reassembler()
        out = [r.feed(f) for f in frames]
        assert out[-1] == m and all(o is None for o in out[:-1])
    frames = isotp.segment(bytes(500), 64, True)
    r = isotp.Reassembler()
    r.feed(frames[0])
    with pytest.raises(LinkError) as e:
        r.feed(frames[2])
    assert e.value.code == ERR_SEQUENCE
    assert isotp.segment(bytes(5000), 64, True)[0][:6] == bytes([0x10, 0, 0, 0, 0x13, 0x88])  # escape FF


def test_isotp_against_can_isotp():
    """Our segmentation is accepted by can-isotp's receiver, and its segmentation by ours."""
    tp = pytest.importorskip("isotp")
    sent = []
    rxq = []
    params = dict(can_fd=True, tx_data_length=64, max_frame_size=70000, blocksize=0, stmin=0, tx_padding=0xCC)
    addr = tp.Address(tp.AddressingMode.Normal_11bits, txid=0x6A8, rxid=0x6A0)
    layer = tp.TransportLayerLogic(rxfn=lambda timeout: rxq.pop(0) if rxq else None, txfn=sent.append,
                                   address=addr, params=params)
    msg_bytes = bytes(np.random.default_rng(9).integers(0, 256, 5000, dtype=np.uint8))
    for payload in isotp.segment(msg_bytes, 64, True):
        rxq.append(tp.CanMessage(arbitration_id=0x6A0, data=payload, is_fd=True))
        layer.process()
    assert layer.recv() == msg_bytes
    layer.send(msg_bytes)
    layer.process()
    frames = [bytes(m.data) for m in sent if m.arbitration_id == 0x6A8 and m.data[0] >> 4 == 1]
    assert frames, "no first frame"
    rxq.append(tp.CanMessage(arbitration_id=0x6A0, data=bytes([0x30, 0, 0]), is_fd=True))
    for _ in range(300):
        layer.process()
    ours = isotp.Reassembler()
    got = None
    for m in sent:
        if m.arbitration_id == 0x6A8 and m.data[0] >> 4 in (1, 2):
            got = ours.feed(bytes(m.data)) or got
    assert got == msg_bytes


def test_messages_roundtrip():
    m = VEC["msg"]
    cfg = msg.decode_config(bytes.fromhex(m["config"]))
    assert cfg["sensor"]["cols"] == 32 and cfg["grid"]["cell"] == 0.1 and cfg["reg"]["enable"] == 0
    assert msg.encode_config(cfg).hex() == m["config"]
    haa = msg.decode_haa(bytes.fromhex(m["haa"]))
    assert haa["vehicle_pos"] == (1.0, 2.0, 30.0) and msg.encode_haa(haa).hex() == m["haa"]
    fr = msg.decode_frame(bytes.fromhex(m["frame"]))
    assert fr["number"] == 7 and fr["ranges"][1, 2] == 0 and fr["flags"][11] == 1
    f = msg.counts_to_float(fr["ranges"], fr["range_scale"])
    assert f.dtype == np.float32 and f[0, 0] == np.float32(20000 * 0.001)
    pose = msg.decode_pose(bytes.fromhex(m["pose"]))
    assert pose["cells_hit"] == 20000 and pose["cov"][5, 5] == 0.035
    sites = msg.decode_sites(bytes.fromhex(m["sites"]))
    assert sites["n_sites"] == 2 and sites["sites"][1]["row"] == 44
    st = msg.decode_status(bytes.fromhex(m["status"]))
    assert st["counters"]["rej_crc"] == 6 and msg.encode_status(st).hex() == m["status"]
    t = msg.decode_map_tile(bytes.fromhex(m["map_tile"]))
    assert t["data"].tolist() == [[0, 1, 2], [3, 4, 5]]
    assert msg.quantise([0.0, np.nan, 1.0, 1e9], 0.001).tolist() == [0, 0, 1000, 0]


# ---------------------------------------------------------------- message descriptions (msg_desc.h)
def _c_fields(macro):
    """[(type, member)] of one X-macro list of fsw/src/link/msg_desc.h."""
    import re
    text = (ROOT / "fsw" / "src" / "link" / "msg_desc.h").read_text()
    body = text.split("#define %s(X)" % macro, 1)[1].split("\n\n", 1)[0]
    return re.findall(r"X\((U32|F64),\s*([\w.]+)\)", body)


_PY_TYPE = {"I": "U32", "d": "F64"}


def _py_flat(fields, group=None):
    out = []
    for name, t in fields:
        full = name if group is None else "%s.%s" % (group, name)
        if t in ("3d", "4d"):
            out += [("F64", "%s.%s" % (full, c)) for c in ("xyz" if t == "3d" else "wxyz")]
        else:
            out.append((_PY_TYPE[t], full))
    return out


def test_python_config_layout_is_the_c_description():
    """sil/flight/link/msg.py's CONFIGURE and RUN_HAA layouts are the field lists that msg.c walks: the same
    members, types and order (issue 16: the two sides are described once and cannot drift)."""
    py_cfg = [f for g, fl in msg.CONFIG_GROUPS for f in _py_flat(fl, g)]
    assert py_cfg == _c_fields("HDA_MSG_CONFIG_FIELDS")
    assert _py_flat(msg.HAA_FIELDS) == _c_fields("HDA_MSG_HAA_FIELDS")
    assert len(py_cfg) == 38 and len(_c_fields("HDA_MSG_HAA_FIELDS")) == 20


def test_python_defaults_are_the_library_defaults():
    """msg.config_default() / haa_default() equal hda_config_default / hda_haa_params_default of the
    library, member by member."""
    from sil.flight import binding as fswlib, haa as haa_binding, lib
    if not lib.lib_path().exists():
        pytest.skip("libhda.so not built")
    c = fswlib.default_config()
    for g, fl in msg.CONFIG_GROUPS:
        for k, _ in fl:
            assert getattr(getattr(c, g), k) == msg.config_default()[g][k], (g, k)
    p = haa_binding.default_params()
    for k, t in msg.HAA_FIELDS:
        want = msg.haa_default()[k]
        got = getattr(p, k)
        if t in ("3d", "4d"):
            got = tuple(getattr(got, a) for a in ("xyz" if t == "3d" else "wxyz"))
            want = tuple(float(v) for v in want)
        assert got == want, k
