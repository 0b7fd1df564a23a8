"""Record a scenario's flight-library inputs for the C benchmark replay (bench/bench_replay.c).

python -m sil record --scenario FILE.npz | --kind lunar|gantry [--seed N]
                     --out FILE.hdarec [--frames N] [--set GROUP.FIELD=VALUE] [--haa NAME=VALUE]

The recording holds exactly what `python -m sil run --link inproc` hands the library: the
hda_config_t bytes (flight_config -> config_struct, as InprocFlight.configure), every frame as pushed (number,
time tag, prior pose, the float32 ranges the link decodes from its 16-bit counts, the pixel
flags) and the hda_haa_params_t bytes of the flight HAA parameters. So replaying it is the real
workload of the default scenarios, not a synthetic stand-in.

The HAA parameters carry the vehicle pose of the LAST REGISTERED frame (sil/run.py passes the
pose hda_push_frame returned for the last frame), which a recording cannot know: the file stores
the last frame's prior there, and a replay overwrites vehicle_pos / vehicle_att with the pose of
the last push_frame result (bench_replay.c and replay() below both do).

File format (version 1; little-endian; the two struct blobs are the host ABI's native bytes,
their sizes are checked against the library's sizeof by every reader):

    offset  size  field
    0       8     magic "HDAREC\\0\\1"
    8       4     u32 version (1)
    12      4     u32 config_size        sizeof(hda_config_t)
    16      4     u32 haa_params_size    sizeof(hda_haa_params_t)
    20      4     u32 n_frames
    24      4     u32 cols               FPA columns
    28      4     u32 rows               FPA rows
    32      4     u32 seed               of the scenario (information)
    36      4     u32 stride             of the scenario (information)
    40      8     char kind[8]           "lunar" / "gantry", NUL padded (information)
    48      config_size      hda_config_t bytes
    ...     haa_params_size  hda_haa_params_t bytes (vehicle pose: the last prior, see above)
    then n_frames records of 68 + 5 * cols * rows bytes:
            u32 number, f64 time_s, f64 t[3] (x, y, z), f64 q[4] (w, x, y, z),
            f32 range[rows * cols] (row-major), u8 flags[rows * cols]
    then    8     magic "HDAEND\\0\\1"
"""
from __future__ import annotations

import ctypes as C
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .flight import haa as hb
from .flight.binding import Fsw, config_struct
from .flight.config import flight_config, haa_params, parse_assignments, parse_overrides
from .flight.lib import Config, HaaParams, Quat, Vec3, load
from .flight.quantise import wire_ranges
from .run import load_or_generate
from .sim import scenario as scn

MAGIC = b"HDAREC\x00\x01"
END_MAGIC = b"HDAEND\x00\x01"
VERSION = 1
HEADER = struct.Struct("<8sIIIIIIII8s")  # 48 bytes
FRAME_HDR = struct.Struct("<Id3d4d")      # 68 bytes
assert HEADER.size == 48 and FRAME_HDR.size == 68


class RecordError(ValueError):
    pass


@dataclass
class Recording:
    config: bytes
    haa_params: bytes
    cols: int
    rows: int
    seed: int
    stride: int
    kind: str
    number: np.ndarray      # u32 [N]
    time_s: np.ndarray      # f64 [N]
    prior: np.ndarray       # f64 [N, 7] t xyz, q wxyz
    range: np.ndarray       # f32 [N, rows, cols]
    flags: np.ndarray       # u8 [N, rows, cols]

    @property
    def n_frames(self) -> int:
        return int(self.number.size)


def recording_inputs(sc, config_overrides=None, haa_extra=None, max_frames=None):
    """(config bytes, HAA params bytes, frame iterator) of a scenario, as run.py's inproc path builds them."""
    c = config_struct(flight_config(sc, config_overrides))
    Fsw(c)  # hda_init validates it
    cfg = bytes(c)
    lib = load()
    if len(cfg) != lib.hda_config_size():
        raise RecordError(f"config mirror {len(cfg)} B != sizeof(hda_config_t) {lib.hda_config_size()} B")
    n = sc.n_frames if max_frames is None else min(int(max_frames), sc.n_frames)
    last = n - 1
    params = haa_params(sc, sc.prior_pos[last], sc.prior_quat[last], haa_extra)
    haa = bytes(hb.make_params(**params))

    def frames():
        for k in range(n):
            rngf = np.ascontiguousarray(wire_ranges(sc.range[k])[2], dtype=np.float32)
            flags = np.ascontiguousarray(sc.flags[k], dtype=np.uint8)
            prior = tuple(float(v) for v in sc.prior_pos[k]) + tuple(float(v) for v in sc.prior_quat[k])
            yield k + 1, float(sc.t[k]), prior, rngf, flags
    return cfg, haa, n, frames()


def write(path, sc, config_overrides=None, haa_extra=None, max_frames=None) -> int:
    """Write the recording of scenario sc to path (atomically); returns the number of frames."""
    cfg, haa, n, frames = recording_inputs(sc, config_overrides, haa_extra, max_frames)
    cols, rows = int(sc.sensor["cols"]), int(sc.sensor["rows"])
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    kind = sc.kind.encode()[:8]
    with open(tmp, "wb") as f:
        f.write(HEADER.pack(MAGIC, VERSION, len(cfg), len(haa), n, cols, rows, int(sc.seed),
                            int(sc.meta.get("stride", 1)), kind))
        f.write(cfg)
        f.write(haa)
        for number, time_s, prior, rngf, flags in frames:
            if rngf.shape != (rows, cols) or flags.shape != (rows, cols):
                raise RecordError(f"frame {number}: shape {rngf.shape} != ({rows}, {cols})")
            f.write(FRAME_HDR.pack(number, time_s, *prior))
            f.write(rngf.astype("<f4", copy=False).tobytes())
            f.write(flags.tobytes())
        f.write(END_MAGIC)
    tmp.replace(path)
    return n


def read(path, lib=None) -> Recording:
    """Read a recording; checks magic, version, sizes (against the library when lib is given), length."""
    b = Path(path).read_bytes()
    if len(b) < HEADER.size:
        raise RecordError(f"{path}: truncated header ({len(b)} B)")
    magic, ver, cfg_sz, haa_sz, n, cols, rows, seed, stride, kind = HEADER.unpack_from(b, 0)
    if magic != MAGIC:
        raise RecordError(f"{path}: bad magic {magic!r} (not an hda recording)")
    if ver != VERSION:
        raise RecordError(f"{path}: format version {ver} != {VERSION}")
    if lib is not None:
        if cfg_sz != lib.hda_config_size():
            raise RecordError(f"{path}: config {cfg_sz} B != sizeof(hda_config_t) {lib.hda_config_size()} B "
                              "(recorded by another library version: record again)")
        if haa_sz != C.sizeof(HaaParams):
            raise RecordError(f"{path}: HAA params {haa_sz} B != sizeof(hda_haa_params_t) {C.sizeof(HaaParams)} B")
    npx = cols * rows
    rec_sz = FRAME_HDR.size + 5 * npx
    want = HEADER.size + cfg_sz + haa_sz + n * rec_sz + len(END_MAGIC)
    if len(b) != want:
        raise RecordError(f"{path}: {len(b)} B, expected {want} B for {n} frames of {cols}x{rows} (truncated?)")
    if b[-len(END_MAGIC):] != END_MAGIC:
        raise RecordError(f"{path}: bad end magic")
    off = HEADER.size
    cfg = b[off:off + cfg_sz]
    off += cfg_sz
    haa = b[off:off + haa_sz]
    off += haa_sz
    number = np.zeros(n, np.uint32)
    time_s = np.zeros(n)
    prior = np.zeros((n, 7))
    rng = np.zeros((n, rows, cols), np.float32)
    flags = np.zeros((n, rows, cols), np.uint8)
    for k in range(n):
        h = FRAME_HDR.unpack_from(b, off)
        number[k], time_s[k], prior[k] = h[0], h[1], h[2:]
        off += FRAME_HDR.size
        rng[k] = np.frombuffer(b, "<f4", npx, off).reshape(rows, cols)
        off += 4 * npx
        flags[k] = np.frombuffer(b, np.uint8, npx, off).reshape(rows, cols)
        off += npx
    return Recording(config=cfg, haa_params=haa, cols=cols, rows=rows, seed=seed, stride=stride,
                     kind=kind.rstrip(b"\x00").decode(errors="replace"), number=number, time_s=time_s,
                     prior=prior, range=rng, flags=flags)


def replay(rec: Recording, lib_path=None, max_frames=None) -> dict:
    """Replay a recording through the library in this process, as bench_replay.c does: returns poses
    (N, 7), the push statuses, dem, dem_raw, confidence and the HAA result (vehicle pose of the HAA
    parameters = the last push_frame result's pose)."""
    cfg = Config.from_buffer_copy(rec.config)
    fsw = Fsw(cfg, lib_path)
    n = rec.n_frames if max_frames is None else min(int(max_frames), rec.n_frames)
    poses = np.zeros((n, 7))
    status = np.zeros(n, int)
    for k in range(n):
        r = fsw.push_frame(int(rec.number[k]), float(rec.time_s[k]), rec.range[k], rec.flags[k],
                           rec.prior[k, :3], rec.prior[k, 3:])
        poses[k, :3], poses[k, 3:] = r.pos, r.quat
        status[k] = r.status
    fsw.finish_dem()
    p = HaaParams.from_buffer_copy(rec.haa_params)
    p.vehicle_pos = Vec3(*poses[-1, :3])
    p.vehicle_att = Quat(*poses[-1, 3:])
    res = fsw.run_haa(p)
    return {"poses": poses, "status": status, "dem": fsw.dem(), "dem_raw": fsw.dem_raw(),
            "confidence": fsw.confidence(), "haa": res}


# ------------------------------------------------------------------ CLI
def add_arguments(p):
    """Record a scenario's library inputs for the benchmark replay (bench/bench_replay.c)."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--scenario", help="scenario .npz (python -m sil scenario)")
    src.add_argument("--kind", choices=["lunar", "gantry"], help="generate a scenario of this kind")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True, help="output .hdarec")
    p.add_argument("--frames", type=int, default=None, help="record only the first N frames")
    p.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE",
                   help="flight configuration override, as in `sil run`")
    p.add_argument("--haa", action="append", default=[], metavar="NAME=VALUE", help="HAA parameter override")


def main(args) -> int:
    t0 = time.perf_counter()
    sc = load_or_generate(args)
    dig = sc.meta.get("generator_digest")
    if dig is not None and dig != scn.generator_digest():
        print(f"record: warning: {args.scenario} was generated by other simulator code "
              f"(digest {dig}, now {scn.generator_digest()})", file=sys.stderr)
    n = write(args.out, sc, parse_overrides(args.set), parse_assignments(args.haa), args.frames)
    size = Path(args.out).stat().st_size
    print(f"{args.out}: {sc.kind} seed {sc.seed}, {n} frames {sc.sensor['cols']}x{sc.sensor['rows']}, "
          f"{size / 1e6:.1f} MB, {time.perf_counter() - t0:.1f} s")
    return 0
