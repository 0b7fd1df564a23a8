"""Message body codecs matching fsw/src/link/msg.c (docs/icd.md section 4). Big-endian."""
import math
import struct

import numpy as np

from .errors import LinkError, ERR_MSG

# APIDs
CONFIGURE, RESET, FRAME, FINISH_DEM, RUN_HAA, LOAD_DEM, MAP_REQUEST, STATUS_REQUEST, SHUTDOWN = range(0x100, 0x109)
ACK, POSE, SITES, MAP_TILE, STATUS, REJECT, ANCHOR = range(0x200, 0x207)
TC_APIDS = {CONFIGURE: "configure", RESET: "reset", FRAME: "frame", FINISH_DEM: "finish_dem", RUN_HAA: "run_haa",
            LOAD_DEM: "load_dem", MAP_REQUEST: "map_request", STATUS_REQUEST: "status_request",
            SHUTDOWN: "shutdown"}
TM_APIDS = {ACK: "ack", POSE: "pose", SITES: "sites", MAP_TILE: "map_tile", STATUS: "status", REJECT: "reject",
            ANCHOR: "anchor"}

RANGE_U16, RANGE_U32, RANGE_F32 = 1, 2, 3
MAP_DEM, MAP_DEM_RAW, MAP_CONF, MAP_CLASS, MAP_SAFE = 1, 2, 3, 4, 5
MAP_NAMES = {"dem": MAP_DEM, "dem_raw": MAP_DEM_RAW, "confidence": MAP_CONF, "conf": MAP_CONF,
             "class": MAP_CLASS, "class_map": MAP_CLASS, "safe": MAP_SAFE, "safe_map": MAP_SAFE}
MAP_DTYPE = {MAP_DEM: ">f4", MAP_DEM_RAW: ">f4", MAP_CONF: ">u2", MAP_CLASS: "u1", MAP_SAFE: "u1"}
DEFAULT_TILE_BYTES = 16384
ALL_TILES = 0xFFFF

COUNTERS = ["rx_bytes", "rx_packets", "tx_packets", "cmd_ok", "cmd_err", "rej_crc", "rej_length", "rej_apid",
            "rej_framing", "rej_overflow", "rej_sequence", "rej_version", "rej_msg", "rej_timeout", "seq_gaps",
            "tx_drops", "can_frames", "slcan_cmds"]

# ------------------------------------------------------------------ configuration
SENSOR_FIELDS = [("cols", "I"), ("rows", "I"), ("f", "d"), ("cx", "d"), ("cy", "d"), ("range_min", "d"),
                 ("range_max", "d"), ("beam_sigma_px", "d")]
GRID_FIELDS = [("x0", "d"), ("y0", "d"), ("cell", "d"), ("rows", "I"), ("cols", "I")]
SR_FIELDS = [("outlier_min_hits", "I"), ("outlier_abs_m", "d"), ("outlier_k_sigma", "d"), ("min_weight", "d"),
             ("footprint_scale", "d"), ("filter_iters", "I"), ("filter_gain", "d"), ("filter_min_hits", "I"),
             ("res_weight_power", "d")]
REG_FIELDS = [("enable", "I"), ("anchor_frames", "I"), ("min_hits", "I"), ("levels", "I"), ("max_iter", "I"),
              ("pixel_stride", "I"), ("tol_rot_rad", "d"), ("tol_trans_m", "d"), ("huber_k_m", "d"),
              ("degeneracy_ratio", "d"), ("max_correction_m", "d"), ("max_correction_rad", "d"),
              ("min_inlier_frac", "d"), ("pred_rw_m", "d"), ("pred_rw_rad", "d"), ("noise_sigma_m", "d")]
CONFIG_GROUPS = [("sensor", SENSOR_FIELDS), ("grid", GRID_FIELDS), ("sr", SR_FIELDS), ("reg", REG_FIELDS)]
CONFIG_FMT = ">" + "".join(t for _, fl in CONFIG_GROUPS for _, t in fl)
assert struct.calcsize(CONFIG_FMT) == 252


def config_default():
    """hda_config_default() of fsw/src/hda.c."""
    return {
        "sensor": dict(cols=128, rows=128, f=64.0 / math.tan(0.5 * 8.0 * math.pi / 180.0), cx=63.5, cy=63.5,
                       range_min=1.0, range_max=3000.0, beam_sigma_px=0.4),
        "grid": dict(x0=-35.84, y0=-35.84, cell=0.07, rows=1024, cols=1024),
        "sr": dict(outlier_min_hits=3, outlier_abs_m=1.0, outlier_k_sigma=5.0, min_weight=0.05, footprint_scale=1.0,
                   filter_iters=6, filter_gain=1.0, filter_min_hits=1, res_weight_power=2.0),
        "reg": dict(enable=1, anchor_frames=1, min_hits=1, levels=3, max_iter=20, pixel_stride=1, tol_rot_rad=1e-5,
                    tol_trans_m=0.01, huber_k_m=0.10, degeneracy_ratio=1e-6, max_correction_m=10.0,
                    max_correction_rad=0.05, min_inlier_frac=0.5, pred_rw_m=0.1,
                    pred_rw_rad=3.5e-4, noise_sigma_m=0.05),
    }


def merge_config(cfg):
    """Defaults overridden by the groups / fields given in cfg."""
    out = config_default()
    for g, fields in (cfg or {}).items():
        if g not in out:
            raise KeyError("unknown configuration group %r" % g)
        for k, v in fields.items():
            if k not in out[g]:
                raise KeyError("unknown field %s.%s" % (g, k))
            out[g][k] = v
    return out


def _cast(t, v):
    return int(v) if t in ("I", "i") else float(v)


def encode_config(cfg):
    c = merge_config(cfg)
    vals = [_cast(t, c[g][k]) for g, fl in CONFIG_GROUPS for k, t in fl]
    return struct.pack(CONFIG_FMT, *vals)


def decode_config(b):
    if len(b) != 252:
        raise LinkError(ERR_MSG, "configure length %d" % len(b))
    vals = iter(struct.unpack(CONFIG_FMT, b))
    return {g: {k: next(vals) for k, _ in fl} for g, fl in CONFIG_GROUPS}


# ------------------------------------------------------------------ frame
FRAME_HDR_FMT = ">IdHHHHBBHd3d4d"
FRAME_HDR_LEN = struct.calcsize(FRAME_HDR_FMT)
assert FRAME_HDR_LEN == 88


def pose_tuple(p):
    """Pose dict {'t': (x,y,z), 'q': (w,x,y,z)} or 7-tuple (tx,ty,tz,qw,qx,qy,qz) -> 7 floats."""
    if isinstance(p, dict):
        return tuple(float(v) for v in list(p["t"]) + list(p["q"]))
    return tuple(float(v) for v in p)


def encode_frame(number, time_s, ranges, prior, flags=None, fmt=RANGE_U16, scale=None, row0=0, nrows=None,
                 total_rows=None):
    """Body of one FRAME packet. ranges: 2-D array (rows x cols) in metres for U16/U32 (quantised with
    round(r / scale), 0 = no return; F32 sent as is), or already-integer counts (dtype uint16/uint32).
    row0/nrows/total_rows: this packet carries rows row0..row0+nrows-1 of a total_rows frame."""
    ranges = np.asarray(ranges)
    rows_here, cols = ranges.shape
    total_rows = rows_here if total_rows is None else total_rows
    nrows = rows_here if nrows is None else nrows
    if fmt == RANGE_F32:
        payload = np.ascontiguousarray(ranges, dtype=">f4").tobytes()
        scale = 0.0 if scale is None else scale
    else:
        if scale is None:
            raise ValueError("scale needed for integer ranges")
        dt = ">u2" if fmt == RANGE_U16 else ">u4"
        if ranges.dtype.kind in "ui":
            counts = ranges
        else:
            counts = quantise(ranges, scale, fmt)
        payload = np.ascontiguousarray(counts, dtype=dt).tobytes()
    has_flags = flags is not None
    hdr = struct.pack(FRAME_HDR_FMT, int(number), float(time_s), cols, total_rows, row0, nrows, fmt,
                      1 if has_flags else 0, 0, float(scale), *pose_tuple(prior))
    if has_flags:
        payload += np.ascontiguousarray(flags, dtype=np.uint8).tobytes()
    return hdr + payload


def quantise(ranges_m, scale, fmt=RANGE_U16):
    """Counts of ranges in metres: round(r / scale); NaN, <= 0 or too large -> 0 (no return)."""
    r = np.asarray(ranges_m, dtype=np.float64)
    top = 65535 if fmt == RANGE_U16 else 0xFFFFFFFF
    with np.errstate(invalid="ignore"):
        c = np.rint(r / scale)
        bad = ~np.isfinite(c) | (c <= 0) | (c > top)
    c = np.where(bad, 0, c)
    return c.astype(np.uint16 if fmt == RANGE_U16 else np.uint32)


def counts_to_float(counts, scale):
    """What the FSW feeds the library: float32((double)count * scale), 0 -> 0."""
    c = np.asarray(counts).astype(np.float64)
    return np.where(c == 0, 0.0, c * scale).astype(np.float32)


def decode_frame(b):
    if len(b) < FRAME_HDR_LEN:
        raise LinkError(ERR_MSG, "frame header")
    v = struct.unpack_from(FRAME_HDR_FMT, b, 0)
    h = dict(number=v[0], time_s=v[1], cols=v[2], rows=v[3], row0=v[4], nrows=v[5], format=v[6], has_flags=v[7],
             range_scale=v[9], prior=v[10:17])
    es = {RANGE_U16: 2, RANGE_U32: 4, RANGE_F32: 4}.get(h["format"])
    cells = h["cols"] * h["nrows"]
    if es is None or len(b) != FRAME_HDR_LEN + cells * (es + h["has_flags"]):
        raise LinkError(ERR_MSG, "frame payload")
    dt = {RANGE_U16: ">u2", RANGE_U32: ">u4", RANGE_F32: ">f4"}[h["format"]]
    h["ranges"] = np.frombuffer(b, dtype=dt, count=cells, offset=FRAME_HDR_LEN).reshape(h["nrows"], h["cols"])
    if h["has_flags"]:
        h["flags"] = np.frombuffer(b, dtype=np.uint8, count=cells, offset=FRAME_HDR_LEN + cells * es)
    return h


# ------------------------------------------------------------------ HAA parameters
HAA_FIELDS = [("radius_m", "d"), ("h_tol_m", "d"), ("slope_tol_rad", "d"), ("c_req", "I"), ("step", "I"),
              ("margin_m", "d"), ("vehicle_pos", "3d"), ("vehicle_att", "4d"), ("divert_max_m", "d"),
              ("w_rough", "d"), ("w_slope", "d"), ("w_margin", "d"), ("w_divert", "d"), ("n_sites", "I"),
              ("h_tol_psf", "I"), ("clear_m", "d")]
HAA_FMT = ">" + "".join(t for _, t in HAA_FIELDS)
assert struct.calcsize(HAA_FMT) == 152


def haa_default():
    """hda_haa_params_default() of fsw/src/haa/haa.c."""
    return dict(radius_m=1.5, h_tol_m=0.30, slope_tol_rad=10.0 * math.pi / 180.0, c_req=1, step=1, margin_m=0.0,
                vehicle_pos=(0.0, 0.0, 500.0), vehicle_att=(0.0, 1.0, 0.0, 0.0), divert_max_m=30.0, w_rough=1.0,
                w_slope=1.0, w_margin=1.0, w_divert=1.0, n_sites=5, h_tol_psf=0, clear_m=0.5 + 0.1)


def encode_haa(params=None):
    p = haa_default()
    for k, v in (params or {}).items():
        if k not in p:
            raise KeyError("unknown HAA parameter %r" % k)
        p[k] = v
    vals = []
    for k, t in HAA_FIELDS:
        if t in ("3d", "4d"):
            vals += [float(x) for x in p[k]]
        else:
            vals.append(_cast(t, p[k]))
    return struct.pack(HAA_FMT, *vals)


def decode_haa(b):
    if len(b) != struct.calcsize(HAA_FMT):
        raise LinkError(ERR_MSG, "haa length")
    v = list(struct.unpack(HAA_FMT, b))
    out = {}
    for k, t in HAA_FIELDS:
        n = 3 if t == "3d" else 4 if t == "4d" else 1
        out[k] = tuple(v[:n]) if n > 1 else v[0]
        del v[:n]
    return out


# ------------------------------------------------------------------ pose telemetry
POSE_FMT = ">iI7d36d3I4d6I"
assert struct.calcsize(POSE_FMT) == 420


def encode_pose(status, r):
    return struct.pack(POSE_FMT, status, r["number"], *r["pose"], *r["cov"], r["reg_status"], r["degenerate_dirs"],
                       r["iterations"], r["residual_rms_m"], r["inlier_frac"], r["correction_m"], r["correction_rad"],
                       r["px_used"], r["px_flagged"], r["px_no_return"], r["px_off_dem"], r["px_outlier"],
                       r["cells_hit"])


def decode_pose(b):
    if len(b) != 420:
        raise LinkError(ERR_MSG, "pose length %d" % len(b))
    v = struct.unpack(POSE_FMT, b)
    names = ["reg_status", "degenerate_dirs", "iterations", "residual_rms_m", "inlier_frac", "correction_m",
             "correction_rad", "px_used", "px_flagged", "px_no_return", "px_off_dem", "px_outlier", "cells_hit"]
    out = dict(status=v[0], number=v[1], pose=v[2:9], t=v[2:5], q=v[5:9], cov=np.array(v[9:45]).reshape(6, 6))
    out.update(zip(names, v[45:]))
    return out


# ------------------------------------------------------------------ sites
# SITES: the call status, the header of hda_haa_result_t (its counts, then the operating point the flight
# applied), then per site hda_haa_site_t; the lists of fsw/src/link/msg_desc.h in order (docs/icd.md 4.3).
SITES_HDR_FIELDS = [("status", "i"), ("n_sites", "I"), ("aim_x", "d"), ("aim_y", "d"), ("n_evaluated", "I"),
                    ("n_safe", "I"), ("n_candidates", "I"), ("n_rock", "I"), ("n_hole", "I"), ("n_slope", "I"),
                    ("n_lowconf", "I"), ("n_outside", "I"), ("h_tol_used_m", "d"), ("margin_used_m", "d"),
                    ("slope_tol_used_rad", "d"), ("p_detect", "d"), ("ref_peak_m", "d"), ("sigma_dem_m", "d"),
                    ("sigma_dem_p50_m", "d"), ("sigma_slope_rad", "d"), ("op_met", "I")]
SITE_FIELDS = [("x", "d"), ("y", "d"), ("z", "d"), ("row", "I"), ("col", "I"), ("slope_rad", "d"),
               ("roughness_m", "d"), ("margin", "I"), ("confidence", "d"), ("divert_m", "d"), ("score", "d"),
               ("clearance_m", "d")]
SITES_HDR_FMT = ">" + "".join(t for _, t in SITES_HDR_FIELDS)
SITE_FMT = ">" + "".join(t for _, t in SITE_FIELDS)
SITE_NAMES = [k for k, _ in SITE_FIELDS]
SITES_HDR_LEN, SITE_LEN = struct.calcsize(SITES_HDR_FMT), struct.calcsize(SITE_FMT)
assert SITES_HDR_LEN == 124 and SITE_LEN == 84
# the header fields after the counts: the operating point (0 where the result leaves them unset)
SITES_OP_NAMES = [k for k, _ in SITES_HDR_FIELDS[SITES_HDR_FIELDS.index(("h_tol_used_m", "d")):]]


def encode_sites(status, r):
    vals = [status, len(r["sites"])]
    for k, t in SITES_HDR_FIELDS[2:]:
        v = r.get(k, 0) if k in SITES_OP_NAMES else r[k]
        vals.append(_cast(t, v))
    b = struct.pack(SITES_HDR_FMT, *vals)
    for s in r["sites"]:
        b += struct.pack(SITE_FMT, *[_cast(t, s.get(k, 0.0) if k == "clearance_m" else s[k]) for k, t in SITE_FIELDS])
    return b


def decode_sites(b):
    if len(b) < SITES_HDR_LEN:
        raise LinkError(ERR_MSG, "sites length")
    out = dict(zip([k for k, _ in SITES_HDR_FIELDS], struct.unpack_from(SITES_HDR_FMT, b, 0)))
    n = out["n_sites"]
    if len(b) != SITES_HDR_LEN + SITE_LEN * n:
        raise LinkError(ERR_MSG, "sites length")
    out["sites"] = [dict(zip(SITE_NAMES, struct.unpack_from(SITE_FMT, b, SITES_HDR_LEN + SITE_LEN * k)))
                    for k in range(n)]
    return out


# ------------------------------------------------------------------ anchor (the map frame against its anchor)
ANCHOR_FMT = ">4I7d7d4d36d"
ANCHOR_INTS = ["status", "reg_status", "number", "iterations"]
ANCHOR_REALS = ["offset_m", "offset_rad", "residual_rms_m", "inlier_frac"]
assert struct.calcsize(ANCHOR_FMT) == 448


def encode_anchor(r):
    """hda_reanchor_t as sil.flight.binding.reanchor_dict gives it (cov optional: zeros)."""
    cov = np.ravel(r.get("cov", np.zeros(36)))
    return struct.pack(ANCHOR_FMT, *[int(r[k]) for k in ANCHOR_INTS], *r["anchor_prior"], *r["anchor_map"],
                       *[float(r[k]) for k in ANCHOR_REALS], *cov)


def decode_anchor(b):
    """The ANCHOR body as sil.flight.binding.reanchor_dict, with cov (6 x 6)."""
    if len(b) != 448:
        raise LinkError(ERR_MSG, "anchor length %d" % len(b))
    v = struct.unpack(ANCHOR_FMT, b)
    out = dict(zip(ANCHOR_INTS, v[:4]))
    out["anchor_prior"], out["anchor_map"] = list(v[4:11]), list(v[11:18])
    out.update(zip(ANCHOR_REALS, v[18:22]))
    out["cov"] = np.array(v[22:58]).reshape(6, 6)
    return out


# ------------------------------------------------------------------ ack / reject / status
def encode_ack(apid, seq, status, info=0):
    return struct.pack(">HHiI", apid, seq, status, info)


def decode_ack(b):
    if len(b) != 12:
        raise LinkError(ERR_MSG, "ack length")
    a, s, st, i = struct.unpack(">HHiI", b)
    return dict(apid=a, seq=s, status=st, info=i)


def decode_reject(b):
    if len(b) != 12:
        raise LinkError(ERR_MSG, "reject length")
    r, a, s, t = struct.unpack(">iHHI", b)
    return dict(reason=r, apid=a, seq=s, total=t)


def encode_reject(reason, apid, seq, total):
    return struct.pack(">iHHI", reason, apid, seq, total)


STATUS_HDR_FMT = ">IIiHHQIIII"


def encode_status(s):
    cnt = [s["counters"][k] for k in COUNTERS]
    return struct.pack(STATUS_HDR_FMT, s["state"], s["frames"], s["last_error"], s["last_error_apid"], s["link"],
                       s["ctx_bytes"], s["uptime_ms"], s["version"], len(COUNTERS), 0) + struct.pack(
                           ">%dI" % len(COUNTERS), *cnt)


def decode_status(b):
    n0 = struct.calcsize(STATUS_HDR_FMT)
    if len(b) != n0 + 4 * len(COUNTERS):
        raise LinkError(ERR_MSG, "status length %d" % len(b))
    v = struct.unpack_from(STATUS_HDR_FMT, b, 0)
    if v[8] != len(COUNTERS):
        raise LinkError(ERR_MSG, "status counters")
    cnt = struct.unpack_from(">%dI" % len(COUNTERS), b, n0)
    return dict(state=v[0], frames=v[1], last_error=v[2], last_error_apid=v[3], link=v[4], ctx_bytes=v[5],
                uptime_ms=v[6], version=v[7], counters=dict(zip(COUNTERS, cnt)))


# ------------------------------------------------------------------ maps and DEM loading
def encode_map_request(map_id, tile=ALL_TILES, tile_bytes=0):
    return struct.pack(">BBHI", map_id, 0, tile, tile_bytes)


def decode_map_tile(b):
    if len(b) < 16:
        raise LinkError(ERR_MSG, "tile header")
    m, e, t, nt, rows, cols, r0, nr, _ = struct.unpack_from(">BBHHHHHHH", b, 0)
    dt = MAP_DTYPE.get(m)
    if dt is None or len(b) != 16 + nr * cols * e:
        raise LinkError(ERR_MSG, "tile payload")
    data = np.frombuffer(b, dtype=dt, count=nr * cols, offset=16).reshape(nr, cols)
    return dict(map=m, elem=e, tile=t, n_tiles=nt, rows=rows, cols=cols, row0=r0, nrows=nr, data=data)


def encode_map_tile(map_id, tile, n_tiles, rows, cols, row0, data):
    data = np.ascontiguousarray(data, dtype=MAP_DTYPE[map_id])
    e = data.dtype.itemsize
    return struct.pack(">BBHHHHHHH", map_id, e, tile, n_tiles, rows, cols, row0, data.shape[0], 0) + data.tobytes()


def encode_load_dem(dem, hits=None, row0=0, total_rows=None):
    dem = np.asarray(dem, dtype=np.float32)
    nr, cols = dem.shape
    total_rows = nr if total_rows is None else total_rows
    b = struct.pack(">HHHHBBH", total_rows, cols, row0, nr, 0 if hits is None else 1, 0, 0)
    b += np.ascontiguousarray(dem, dtype=">f4").tobytes()
    if hits is not None:
        b += np.ascontiguousarray(hits, dtype=">u2").tobytes()
    return b


def encode_reset(mode=0):
    return struct.pack(">I", mode)
