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
    assert (sites["h_tol_used_m"], sites["margin_used_m"], sites["p_detect"], sites["sigma_slope_rad"],
            sites["op_met"]) == (0.1875, 0.0625, 0.9990234375, 0.00390625, 1)
    assert msg.encode_sites(0, sites).hex() == m["sites"]
    st = msg.decode_status(bytes.fromhex(m["status"]))
    assert st["counters"]["rej_crc"] == 6 and msg.encode_status(st).hex() == m["status"]
    t = msg.decode_map_tile(bytes.fromhex(m["map_tile"]))
    assert t["data"].tolist() == [[0, 1, 2], [3, 4, 5]]
    assert msg.quantise([0.0, np.nan, 1.0, 1e9], 0.001).tolist() == [0, 0, 1000, 0]


# ---------------------------------------------------------------- message descriptions (msg_desc.h)
# The C codecs walk the field lists of fsw/src/link/msg_desc.h. The tests below read those lists and
# check sil/flight/link/msg.py against them, message by message (issue 16: every body is described once, and
# the two sides cannot drift): the Python struct formats are the lists' types in order, and a body
# built from a list with a distinct value in every field decodes in Python to those values under the
# member's name, and Python's encoder writes exactly that body.
import re  # noqa: E402
import struct  # noqa: E402

_LINK = ROOT / "fsw" / "src" / "link"
_DESC = (_LINK / "msg_desc.h").read_text()
_MSG_H = (_LINK / "msg.h").read_text()
_CODE = {"U8": "B", "U16": "H", "U32": "I", "I32": "i", "U64": "Q", "F32": "f", "F64": "d"}
_NP = {"U8": "u1", "U16": ">u2", "U32": ">u4", "F32": ">f4"}
_COUNTERS_C = re.findall(r"HDA_CNT_(\w+)(?: = 0)?,", _MSG_H.split("enum hda_fsw_counter", 1)[1].split("};", 1)[0])
_CONST = {"HDA_CNT_N": len(_COUNTERS_C)}


def _define(name, text=_MSG_H):
    return int(re.search(r"#define %s (0x[0-9a-fA-F]+|\d+)u" % name, text).group(1), 0)


def _list(macro):
    """[(kind, type, member, n)] of HDA_MSG_<macro>_FIELDS; kind X (one field), V (n of an array) or
    R (reserved, member None)."""
    body = _DESC.split("#define HDA_MSG_%s_FIELDS(X, V, R)" % macro, 1)[1].split("\n\n", 1)[0]
    out = []
    for kind, args in re.findall(r"\b([XVR])\(([^()]*)\)", body):
        a = [x.strip() for x in args.split(",")]
        if kind == "X":
            out.append(("X", a[0], a[1], 1))
        elif kind == "V":
            out.append(("V", a[0], a[1], _CONST.get(a[2]) or int(a[2])))
        else:
            out.append(("R", a[0], None, 1))
    assert all(t in _CODE for _, t, _, _ in out), macro
    return out


def _table(macro, elem_arg):
    """{id: type} of a table like HDA_MSG_MAP_ELEMS(M): M(HDA_MAP_DEM, F32) ..."""
    body = _DESC.split("#define %s(%s)" % (macro, elem_arg), 1)[1].split("\n\n", 1)[0]
    return {_define(i): t for i, t in re.findall(r"\b%s\((\w+),\s*(\w+)\)" % elem_arg, body)}


def _fmt(fields):
    return "".join(_CODE[t] * n for _, t, _, n in fields)


def _expand(fmt):
    """'>3d2I' -> 'dddII' (struct formats compared code by code)."""
    return "".join(c * int(n or 1) for n, c in re.findall(r"(\d*)([a-zA-Z])", fmt.lstrip(">")))


def _values(fields, over=None, seed=0):
    """A distinct value for every element: {member: value or [values]} (reserved fields 0)."""
    out = {}
    for i, (kind, t, m, n) in enumerate(fields):
        if kind == "R":
            continue
        vals = []
        for j in range(n):
            k = seed + 3 * i + j + 1
            vals.append(float(k) + 0.25 if t in ("F32", "F64") else -k if t == "I32" else
                        (2 ** 40 + k if t == "U64" else k % 250 + 1))
        out[m] = vals if kind == "V" else vals[0]
    out.update(over or {})
    return out


def _pack(fields, vals):
    parts = []
    for kind, t, m, n in fields:
        v = [0] if kind == "R" else (vals[m] if kind == "V" else [vals[m]])
        parts.append(struct.pack(">" + _CODE[t] * n, *v))
    return b"".join(parts)


_POSE7 = {"t.x": 0, "t.y": 1, "t.z": 2, "q.w": 3, "q.x": 4, "q.y": 5, "q.z": 6}


def _get(d, member):
    """The Python decoder's value of a C member ("sensor.cols", "prior.q.w", "vehicle_pos.x")."""
    head, _, rest = member.partition(".")
    v = d[head]
    if not rest:
        return list(np.ravel(v)) if isinstance(v, (tuple, list, np.ndarray)) else v
    if isinstance(v, dict):
        return _get(v, rest)
    if len(v) == 7:
        return v[_POSE7[rest]]
    return v[("xyz" if len(v) == 3 else "wxyz").index(rest)]


def _check_decoded(fields, vals, d, skip=()):
    for kind, t, m, n in fields:
        if kind != "R" and m not in skip:
            assert _get(d, m) == vals[m], m


def test_description_lists_are_what_the_c_side_compiles():
    """The parser reads the lists the C compiler reads: their lengths are the ICD's figures."""
    lens = {"CONFIG": 252, "RESET": 4, "FRAME_HDR": 88, "EMPTY": 0, "HAA": 152, "LOAD_DEM": 12, "MAP_REQ": 8,
            "ACK": 12, "CALL_STATUS": 4, "POSE": 416, "SITES": 120, "SITE": 84, "MAP_TILE": 16,
            "STATUS": 40 + 4 * 18, "REJECT": 12, "ANCHOR": 448}
    for macro, n in lens.items():
        assert struct.calcsize(">" + _fmt(_list(macro))) == n, macro
    listed = set(re.findall(r"#define HDA_MSG_(\w+)_FIELDS\(X, V, R\)", _DESC))
    assert listed == set(lens), "a list without a test, or a test without a list"
    assert [c.lower() for c in _COUNTERS_C if c != "N"] == msg.COUNTERS


def test_python_apids_and_ids_are_the_c_ones():
    for name in ("CONFIGURE", "RESET", "FRAME", "FINISH_DEM", "RUN_HAA", "LOAD_DEM", "MAP_REQUEST",
                 "STATUS_REQUEST", "SHUTDOWN", "ACK", "POSE", "SITES", "MAP_TILE", "STATUS", "REJECT", "ANCHOR"):
        assert getattr(msg, name) == _define("HDA_APID_" + name), name
    for name in ("U16", "U32", "F32"):
        assert getattr(msg, "RANGE_" + name) == _define("HDA_RANGE_" + name)
    for name in ("DEM", "DEM_RAW", "CONF", "CLASS", "SAFE"):
        assert getattr(msg, "MAP_" + name) == _define("HDA_MAP_" + name)
    assert msg.DEFAULT_TILE_BYTES == _define("HDA_MAP_DEFAULT_TILE_BYTES")


def test_configure_and_run_haa_match_the_description():
    f = _list("CONFIG")
    py = [("%s.%s" % (g, k), t) for g, fl in msg.CONFIG_GROUPS for k, t in fl]
    assert [m for _, _, m, _ in f] == [m for m, _ in py] and _expand(msg.CONFIG_FMT) == _fmt(f)
    vals = _values(f)
    body = _pack(f, vals)
    d = msg.decode_config(body)
    _check_decoded(f, vals, d)
    assert msg.encode_config(d) == body
    f = _list("HAA")
    assert _expand(msg.HAA_FMT) == _fmt(f)
    assert [m for _, _, m, _ in f if "." not in m] == [k for k, t in msg.HAA_FIELDS if t in "Id"]
    vals = _values(f)
    body = _pack(f, vals)
    d = msg.decode_haa(body)
    _check_decoded(f, vals, d)
    assert msg.encode_haa(d) == body


def test_frame_matches_the_description():
    f = _list("FRAME_HDR")
    assert _expand(msg.FRAME_HDR_FMT) == _fmt(f) and msg.FRAME_HDR_LEN == 88
    formats = _table("HDA_MSG_RANGE_FORMATS", "F")
    assert set(formats) == {msg.RANGE_U16, msg.RANGE_U32, msg.RANGE_F32}
    flag_t = re.search(r"#define HDA_MSG_FRAME_FLAG_TYPE (\w+)", _DESC).group(1)
    for fmt_id, elem in formats.items():
        for has_flags in (0, 1):
            vals = _values(f, dict(cols=3, rows=5, row0=1, nrows=2, format=fmt_id, has_flags=has_flags,
                                   range_scale=0.001))
            ranges = np.arange(1, 7, dtype=_NP[elem]).reshape(2, 3)
            flags = np.arange(6, dtype=_NP[flag_t]) % 2 if has_flags else None
            body = _pack(f, vals) + ranges.tobytes() + (flags.tobytes() if has_flags else b"")
            d = msg.decode_frame(body)
            _check_decoded(f, vals, d)
            assert d["ranges"].dtype == np.dtype(_NP[elem]) and d["ranges"].tolist() == ranges.tolist()
            if has_flags:
                assert d["flags"].tolist() == flags.tolist()
            prior = tuple(vals["prior." + k] for k in _POSE7)
            enc = msg.encode_frame(vals["number"], vals["time_s"],
                                   ranges.astype(np.float32) if elem == "F32" else ranges.astype(ranges.dtype.newbyteorder("=")),
                                   prior, flags, fmt_id, vals["range_scale"], row0=1, nrows=2, total_rows=5)
            assert enc == body, (fmt_id, has_flags)


def test_reset_and_empty_bodies_match_the_description():
    f = _list("RESET")
    for mode in (0, 7):
        assert msg.encode_reset(mode) == _pack(f, {"mode": mode})
    assert _list("EMPTY") == []


def test_load_dem_matches_the_description():
    f = _list("LOAD_DEM")
    cell_t = re.search(r"#define HDA_MSG_LOAD_DEM_CELL (\w+)", _DESC).group(1)
    hits_t = re.search(r"#define HDA_MSG_LOAD_DEM_HITS (\w+)", _DESC).group(1)
    dem = np.arange(6, dtype=np.float32).reshape(2, 3) + 0.5
    dem[0, 1] = np.nan
    hits = np.arange(6, dtype=np.uint16).reshape(2, 3) + 300
    for h in (None, hits):
        vals = dict(rows=7, cols=3, row0=4, nrows=2, has_hits=0 if h is None else 1)
        body = _pack(f, vals) + dem.astype(_NP[cell_t]).tobytes() + (b"" if h is None else h.astype(_NP[hits_t]).tobytes())
        assert msg.encode_load_dem(dem, h, row0=4, total_rows=7) == body


def test_map_request_and_tile_match_the_description():
    f = _list("MAP_REQ")
    vals = dict(map=msg.MAP_CLASS, tile=0x1234, tile_bytes=0x01020304)
    assert msg.encode_map_request(msg.MAP_CLASS, 0x1234, 0x01020304) == _pack(f, vals)
    f = _list("MAP_TILE")
    elems = _table("HDA_MSG_MAP_ELEMS", "M")
    assert {k: np.dtype(v) for k, v in msg.MAP_DTYPE.items()} == {k: np.dtype(_NP[t]) for k, t in elems.items()}
    for map_id, t in elems.items():
        data = (np.arange(6).reshape(2, 3) + 1).astype(_NP[t])
        vals = _values(f, dict(map=map_id, elem=data.dtype.itemsize, rows=9, cols=3, row0=4, nrows=2))
        body = _pack(f, vals) + data.tobytes()
        d = msg.decode_map_tile(body)
        _check_decoded(f, vals, d)
        assert d["data"].tolist() == data.tolist()
        assert msg.encode_map_tile(map_id, vals["tile"], vals["n_tiles"], 9, 3, 4, data) == body


def test_ack_reject_match_the_description():
    f = _list("ACK")
    vals = _values(f)
    body = _pack(f, vals)
    d = msg.decode_ack(body)
    _check_decoded(f, vals, d)
    assert msg.encode_ack(d["apid"], d["seq"], d["status"], d["info"]) == body
    f = _list("REJECT")
    vals = _values(f)
    body = _pack(f, vals)
    d = msg.decode_reject(body)
    _check_decoded(f, vals, d)
    assert msg.encode_reject(d["reason"], d["apid"], d["seq"], d["total"]) == body


def test_pose_matches_the_description():
    f = _list("CALL_STATUS") + _list("POSE")
    assert _expand(msg.POSE_FMT) == _fmt(f)
    vals = _values(f)
    body = _pack(f, vals)
    d = msg.decode_pose(body)
    _check_decoded(f, vals, d)
    assert msg.encode_pose(d["status"], dict(d, cov=np.ravel(d["cov"]))) == body


def test_sites_match_the_description():
    head, site = _list("CALL_STATUS") + _list("SITES"), _list("SITE")
    assert _expand(msg.SITES_HDR_FMT) == _fmt(head) and _expand(msg.SITE_FMT) == _fmt(site)
    assert [m for _, _, m, _ in site] == msg.SITE_NAMES
    assert [m for _, _, m, _ in head] == [k for k, _ in msg.SITES_HDR_FIELDS]
    # the operating point of hda_haa_result_t (fsw/include/hda/hda_haa.h) is all in the header
    assert [m for _, _, m, _ in head][-9:] == msg.SITES_OP_NAMES == [
        "h_tol_used_m", "margin_used_m", "slope_tol_used_rad", "p_detect", "ref_peak_m", "sigma_dem_m",
        "sigma_dem_p50_m", "sigma_slope_rad", "op_met"]
    for n in (0, 1, 3):
        vals = _values(head, dict(n_sites=n))
        svals = [_values(site, seed=100 * (k + 1)) for k in range(n)]
        body = _pack(head, vals) + b"".join(_pack(site, v) for v in svals)
        d = msg.decode_sites(body)
        _check_decoded(head, vals, d)
        for k in range(n):
            _check_decoded(site, svals[k], d["sites"][k])
        assert msg.encode_sites(d["status"], d) == body


def test_anchor_matches_the_description():
    f = _list("ANCHOR")
    assert _expand(msg.ANCHOR_FMT) == _fmt(f)
    vals = _values(f)
    body = _pack(f, vals)
    d = msg.decode_anchor(body)
    _check_decoded(f, vals, d)
    assert msg.encode_anchor(d) == body
    with pytest.raises(LinkError):
        msg.decode_anchor(body[:-8])


def test_status_matches_the_description():
    f = _list("STATUS")
    assert _expand(msg.STATUS_HDR_FMT) + "I" * len(msg.COUNTERS) == _fmt(f)
    vals = _values(f, dict(n_counters=len(msg.COUNTERS)))
    body = _pack(f, vals)
    d = msg.decode_status(body)
    _check_decoded(f, vals, dict(d, cnt=[d["counters"][k] for k in msg.COUNTERS]), skip=("n_counters",))
    assert msg.encode_status(d) == body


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


def test_inprocess_load_dem_checks_the_shape():
    """sil.flight's binding passes the DEM's shape to hda_load_dem, which refuses a DEM of the grid's
    number of cells but another shape (HDA_ERR_DEM_SHAPE) and loads the right one row-major."""
    from sil.flight import binding, lib
    from sil.flight.link.errors import CODE
    if not lib.lib_path().exists():
        pytest.skip("libhda.so not built")
    cfg = binding.default_config()
    cfg.sensor.cols = cfg.sensor.rows = 32
    cfg.sensor.cx = cfg.sensor.cy = 15.5
    cfg.grid.rows = cfg.grid.cols = 128
    f = binding.Fsw(cfg)
    wrong = np.zeros((64, 256), np.float32)
    wrong[0, :] = 5.0  # a ridge along the upload's row 0
    with pytest.raises(lib.HdaError) as e:
        f.load_dem(wrong)
    assert e.value.code == CODE["HDA_ERR_DEM_SHAPE"] == -70 and e.value.name == "HDA_ERR_DEM_SHAPE"
    f.load_dem(wrong.reshape(128, 128))
    assert (f.dem()[:2] == 5.0).all() and (f.dem()[2:] == 0.0).all()
