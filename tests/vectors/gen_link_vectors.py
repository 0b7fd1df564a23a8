"""Generate the shared link test vectors from the Python codecs (sil/flight/link):
   tests/vectors/link_vectors.json  (read by tests/python/test_link_codecs.py)
   tests/vectors/link_vectors.h     (read by the CMocka tests tests/unit/test_*.c)
Run once: .venv/bin/python tests/vectors/gen_link_vectors.py (pytest checks they are current)."""
import json
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

import numpy as np  # noqa: E402

from sil.flight.link import cobs, crc, isotp, msg, slcan, spp  # noqa: E402


def pattern(n, seed):
    rng = np.random.default_rng(seed)
    b = rng.integers(0, 256, n, dtype=np.uint8)
    b[rng.random(n) < 0.05] = 0
    return bytes(b)


def build():
    v = {}
    v["crc"] = [dict(data="123456789".encode().hex(), crc16=crc.crc16(b"123456789"), crc32c=crc.crc32c(b"123456789"))]
    p = pattern(1000, 1)
    v["crc"].append(dict(data=p.hex(), crc16=crc.crc16(p), crc32c=crc.crc32c(p)))
    v["cobs"] = []
    for data in [b"", b"\x00", b"\x00\x00", b"\x11\x22\x00\x33", bytes(range(1, 255)), bytes(range(1, 256)),
                 bytes([1] * 254) + b"\x00" + b"\x07", pattern(600, 2)]:
        v["cobs"].append(dict(data=data.hex(), enc=cobs.encode(data).hex()))
    v["spp"] = [
        dict(type=1, apid=msg.STATUS_REQUEST, seq=5, body="", pkt=spp.encode(1, msg.STATUS_REQUEST, 5).hex()),
        dict(type=0, apid=msg.ACK, seq=16383, body=msg.encode_ack(0x102, 7, -40, 3).hex(),
             pkt=spp.encode(0, msg.ACK, 16383, msg.encode_ack(0x102, 7, -40, 3)).hex()),
    ]
    v["slcan"] = []
    for f in [slcan.Frame(0x123, bytes(range(8))), slcan.Frame(0x7FF, b""), slcan.Frame(0x1ABCDEF0, b"\xde\xad", ext=True),
              slcan.Frame(0x6A0, bytes(range(64)), fd=True, brs=True), slcan.Frame(0x6A8, bytes(range(12)), fd=True),
              slcan.Frame(0x10, bytes(range(48)), ext=True, fd=True, brs=True)]:
        v["slcan"].append(dict(id=f.id, ext=int(f.ext), fd=int(f.fd), brs=int(f.brs), data=f.data.hex(),
                               line=slcan.encode(f).decode()))
    v["isotp"] = []
    for n, fl, fd in [(5, 64, True), (40, 64, True), (62, 64, True), (200, 64, True), (5000, 64, True), (20, 8, False),
                      (5000, 8, False)]:
        m = pattern(n, 100 + n)
        v["isotp"].append(dict(msg=m.hex(), frame_len=fl, fd=int(fd), frames=[x.hex() for x in isotp.segment(m, fl, fd)]))
    # messages
    cfg = msg.merge_config({"sensor": dict(cols=32, rows=32, f=80.0, cx=15.5, cy=15.5, range_max=100.0),
                            "grid": dict(x0=-6.4, y0=-6.4, cell=0.1, rows=128, cols=128), "reg": dict(enable=0)})
    m = {}
    m["config"] = msg.encode_config(cfg).hex()
    m["haa"] = msg.encode_haa(dict(radius_m=1.0, h_tol_m=0.2, vehicle_pos=(1.0, 2.0, 30.0),
                                   vehicle_att=(0.0, 1.0, 0.0, 0.0), divert_max_m=6.0, n_sites=3, clear_m=0.75)).hex()
    rng = np.arange(12, dtype=np.float64).reshape(3, 4) * 0.5 + 20.0
    rng[1, 2] = 0.0
    flags = np.zeros((3, 4), np.uint8)
    flags[2, 3] = 1
    m["frame"] = msg.encode_frame(7, 1.25, rng, dict(t=(0.5, -0.25, 30.0), q=(0.0, 1.0, 0.0, 0.0)), flags,
                                  msg.RANGE_U16, 0.001).hex()
    m["frame_f32"] = msg.encode_frame(8, 1.5, rng[:1], (0.0, 0.0, 30.0, 1.0, 0.0, 0.0, 0.0), None, msg.RANGE_F32,
                                      row0=2, nrows=1, total_rows=3).hex()
    pose = dict(number=7, pose=(0.5, -0.25, 30.0, 0.0, 1.0, 0.0, 0.0), cov=[0.001 * k for k in range(36)],
                reg_status=1, degenerate_dirs=2, iterations=9, residual_rms_m=0.03, inlier_frac=0.95,
                correction_m=0.01, correction_rad=1e-4, px_used=1000, px_flagged=3, px_no_return=4, px_off_dem=5,
                px_outlier=6, cells_hit=20000)
    m["pose"] = msg.encode_pose(0, pose).hex()
    sites = dict(aim_x=0.5, aim_y=-0.5, n_evaluated=100, n_safe=50, n_candidates=40, n_rock=10, n_hole=2, n_slope=3,
                 n_lowconf=4, n_outside=5, h_tol_used_m=0.1875, margin_used_m=0.0625, slope_tol_used_rad=0.15625,
                 p_detect=0.9990234375, ref_peak_m=0.21875, sigma_dem_m=0.0234375, sigma_dem_p50_m=0.01953125,
                 sigma_slope_rad=0.00390625, op_met=1,
                 sites=[dict(x=1.0, y=2.0, z=0.01, row=80, col=74, slope_rad=0.01, roughness_m=0.002, margin=8,
                             confidence=5.5, divert_m=1.5, score=0.25, clearance_m=0.625),
                        dict(x=-1.0, y=-2.0, z=-0.01, row=44, col=54, slope_rad=0.02, roughness_m=0.003, margin=7,
                             confidence=4.5, divert_m=2.5, score=0.5, clearance_m=1.875)])
    m["sites"] = msg.encode_sites(0, sites).hex()
    st = dict(state=3, frames=6, last_error=-80, last_error_apid=0xFFFF, link=1, ctx_bytes=80502648, uptime_ms=1234,
              version=1, counters={k: i + 1 for i, k in enumerate(msg.COUNTERS)})
    m["status"] = msg.encode_status(st).hex()
    m["map_request"] = msg.encode_map_request(msg.MAP_CLASS, 3, 4096).hex()
    m["map_tile"] = msg.encode_map_tile(msg.MAP_CONF, 1, 4, 8, 3, 2, np.arange(6, dtype=np.uint16).reshape(2, 3)).hex()
    m["load_dem"] = msg.encode_load_dem(np.array([[1.0, math.nan], [2.5, -1.0]], np.float32),
                                        np.array([[1, 0], [2, 3]], np.uint16)).hex()
    m["reject"] = msg.encode_reject(-80, 0x102, 9, 4).hex()
    m["anchor"] = msg.encode_anchor(dict(status=2, reg_status=1, number=1, iterations=9,
                                         anchor_prior=(0.25, -549.75, 952.5, 0.25, -0.96875, 0.0, 0.0),
                                         anchor_map=(0.3125, -549.6875, 952.53125, 0.25, -0.96875, 0.0, 0.0),
                                         offset_m=0.0546875, offset_rad=7e-5, residual_rms_m=0.049, inlier_frac=0.97,
                                         cov=[1e-6 * k for k in range(36)])).hex()
    v["msg"] = m
    return v


def c_bytes(name, hexs):
    b = bytes.fromhex(hexs)
    body = ", ".join("0x%02X" % x for x in b) if b else "0x00"
    return "static const uint8_t %s[] = { %s };\nstatic const size_t %s_len = %d;\n" % (name, body, name, len(b))


def write_c(v, path):
    out = ["/* Generated by tests/vectors/gen_link_vectors.py from the Python codecs. Do not edit. */",
           "#ifndef LINK_VECTORS_H", "#define LINK_VECTORS_H", "#include <stddef.h>", "#include <stdint.h>",
           "#if defined(__GNUC__)", "#pragma GCC diagnostic ignored \"-Wunused-const-variable\"", "#endif", ""]
    for i, c in enumerate(v["crc"]):
        out.append(c_bytes("crc_v%d" % i, c["data"]))
        out.append("#define CRC_V%d_CRC16 0x%04Xu\n#define CRC_V%d_CRC32C 0x%08Xu" % (i, c["crc16"], i, c["crc32c"]))
    out.append("#define N_COBS_V %d" % len(v["cobs"]))
    for i, c in enumerate(v["cobs"]):
        out.append(c_bytes("cobs_d%d" % i, c["data"]))
        out.append(c_bytes("cobs_e%d" % i, c["enc"]))
    out.append("static const uint8_t *const cobs_data[] = { %s };" % ", ".join("cobs_d%d" % i for i in range(len(v["cobs"]))))
    out.append("static const size_t cobs_data_len[] = { %s };" % ", ".join("%d" % (len(c["data"]) // 2) for c in v["cobs"]))
    out.append("static const uint8_t *const cobs_enc[] = { %s };" % ", ".join("cobs_e%d" % i for i in range(len(v["cobs"]))))
    out.append("static const size_t cobs_enc_len[] = { %s };" % ", ".join("%d" % (len(c["enc"]) // 2) for c in v["cobs"]))
    for i, s in enumerate(v["spp"]):
        out.append(c_bytes("spp_body%d" % i, s["body"]))
        out.append(c_bytes("spp_pkt%d" % i, s["pkt"]))
        out.append("#define SPP_V%d_TYPE %du\n#define SPP_V%d_APID 0x%03Xu\n#define SPP_V%d_SEQ %du" %
                   (i, s["type"], i, s["apid"], i, s["seq"]))
    out.append("#define N_SLCAN_V %d" % len(v["slcan"]))
    out.append("typedef struct { uint32_t id; uint8_t ext, fd, brs, len; const char *data_hex; const char *line; } slcan_vec_t;")
    out.append("static const slcan_vec_t slcan_vec[] = {")
    for s in v["slcan"]:
        out.append('    { 0x%Xu, %d, %d, %d, %d, "%s", "%s" },' % (s["id"], s["ext"], s["fd"], s["brs"], len(s["data"]) // 2,
                                                             s["data"], s["line"].replace("\r", "\\r")))
    out.append("};")
    out.append("#define N_ISOTP_V %d" % len(v["isotp"]))
    for i, s in enumerate(v["isotp"]):
        out.append(c_bytes("isotp_msg%d" % i, s["msg"]))
        out.append(c_bytes("isotp_frames%d" % i, "".join(s["frames"])))
        out.append("static const uint8_t isotp_flen%d[] = { %s };" % (i, ", ".join("%d" % (len(f) // 2) for f in s["frames"])))
        out.append("#define ISOTP_V%d_NFRAMES %d\n#define ISOTP_V%d_FRAME_LEN %d\n#define ISOTP_V%d_FD %d" %
                   (i, len(s["frames"]), i, s["frame_len"], i, s["fd"]))
    for k, h in v["msg"].items():
        out.append(c_bytes("msg_%s" % k, h))
    out.append("#endif")
    path.write_text("\n".join(out) + "\n")


def main():
    v = build()
    (HERE / "link_vectors.json").write_text(json.dumps(v, indent=1) + "\n")
    write_c(v, HERE / "link_vectors.h")


if __name__ == "__main__":
    main()
