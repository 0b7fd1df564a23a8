"""Processor-in-the-loop (issue 18): the bare-metal hda_fsw image (`make pil`, fsw/src/port/baremetal/)
under qemu-system-aarch64 -M virt -cpu cortex-a53 -icount shift=0, driven over the serial link.

    with PilClient() as fsw:               # the flight interface (sil/flight/interface.py)
        fsw.configure(...); fsw.push_frame(...); fsw.finish_dem(); fsw.run_haa(...)
        fsw.pil_metrics()                  # AArch64 instruction counts of every library call

`PilClient` is the serial link's FswClient with scripts/pil-qemu.sh as the executable: the launcher
takes hda_fsw's command line (--link serial:PATH) and gives the harness's pseudo-terminal to qemu as the
PL011 UART, so the packets, codecs and timeouts are the serial link's. The image's port sends one
CALL_COUNT telemetry packet (APID 0x2F0, docs/icd.md section 6) per library call, before the call's own
telemetry; the client takes those out of the stream.

`python -m sil run --scenario FILE --link pil --out DIR` (and `make demo-pil`) run a scenario this way;
metrics.json then holds `pil` (per-frame counts and their mean / p99 / max, finish and HAA counts).
`python -m sil.flight.pil compare A/maps.npz B/maps.npz` compares the maps of two runs bit for bit."""
from __future__ import annotations

import argparse
import math
import os
import shutil
import struct
import sys
from pathlib import Path

import numpy as np

from .link import msg, spp
from .link.client import FswClient
from .link.errors import ERR_MSG, LinkError

REPO = Path(__file__).resolve().parents[2]
LAUNCHER = REPO / "scripts" / "pil-qemu.sh"
IMAGE = Path(os.environ.get("HDA_PIL_IMAGE", REPO / "build" / "pil" / "hda_fsw.elf"))
QEMU = os.environ.get("HDA_PIL_QEMU", "qemu-system-aarch64")

APID_CALL_COUNT = 0x2F0
CALL_COUNT_LEN = 24
BRACKET_INSTR = 4  # INST_RETIRED window minus PMCCNTR window (calls.c reads the event counter outside)
CALL_NAMES = {msg.FRAME: "push_frame", msg.FINISH_DEM: "finish_dem", msg.RUN_HAA: "run_haa"}


def unavailable_reason():
    """None when the PIL path can run here, else why not (for pytest.skip)."""
    if shutil.which(QEMU) is None:
        return f"{QEMU} not installed (Debian qemu-system-arm; scripts/setup.sh --pil)"
    if not IMAGE.exists():
        return f"{IMAGE} not built (make pil: needs gcc-aarch64-linux-gnu and picolibc-aarch64-linux-gnu)"
    return None


def decode_call_count(body: bytes) -> dict:
    if len(body) != CALL_COUNT_LEN:
        raise LinkError(ERR_MSG, "CALL_COUNT body of %d bytes" % len(body))
    apid, _, status, number, instr, cycles = struct.unpack(">HHiIIQ", body)
    return {"call": CALL_NAMES.get(apid, "0x%03X" % apid), "apid": apid, "status": status, "number": number,
            "instr32": instr, "cycles": cycles}


def count_stats(counts) -> dict:
    """mean, p99 and max; p99 is the nearest rank (the ceil(0.99 n)-th smallest), as bench/cg_calls.py
    computes it for the callgrind counts, so the two tables compare like with like."""
    a = np.sort(np.asarray(counts, dtype=np.float64))
    if a.size == 0:
        return {"mean": float("nan"), "p99": float("nan"), "max": float("nan"), "argmax": -1}
    rank = max(1, int(math.ceil(0.99 * a.size)))
    return {"mean": float(a.mean()), "p99": float(a[rank - 1]), "max": float(a[-1]),
            "argmax": int(np.argmax(np.asarray(counts, dtype=np.float64)))}


class PilClient(FswClient):
    """FswClient (serial link) over the bare-metal image under qemu. timeout: seconds per ACK (the
    emulated core runs some 10^8 instructions a second)."""

    def __init__(self, timeout=120.0, stderr=None):
        reason = unavailable_reason()
        if reason is not None:
            raise FileNotFoundError(reason)
        self.calls = []  # CALL_COUNT packets in order (filled by the reader thread)
        super().__init__(link="serial", exe=LAUNCHER, timeout=timeout, stderr=stderr)

    def _on_packet(self, pkt):
        try:
            h, body = spp.decode(pkt)
        except LinkError:
            return super()._on_packet(pkt)
        if h.apid == APID_CALL_COUNT:
            self.calls.append(decode_call_count(body))
            return
        super()._on_packet(pkt)

    def close(self, timeout=5.0):
        """FswClient.close, then wait for the reader thread: it must not outlive the pty, or its next read
        could land on a descriptor number that a later client's openpty has reused (and take its packets)."""
        super().close(timeout)
        th = getattr(getattr(self, "tr", None), "thread", None)
        if th is not None:
            th.join(timeout=timeout)

    def extra_metrics(self) -> dict:
        """The flight interface's extra metrics: pil_metrics."""
        return self.pil_metrics()

    def pil_metrics(self) -> dict:
        """metrics.json's `pil`: instruction counts on the emulated Cortex-A53 (-icount shift=0: one
        PMCCNTR_EL0 tick per instruction; instr32 is the INST_RETIRED event count mod 2^32, which brackets the
        tick reads and so is 4 more when one tick is one instruction)."""
        frames = [c for c in self.calls if c["call"] == "push_frame"]
        fin = [c["cycles"] for c in self.calls if c["call"] == "finish_dem"]
        haa = [c["cycles"] for c in self.calls if c["call"] == "run_haa"]
        # the event counter's window holds the two inner reads of the cycle counter (isb + mrs each)
        consistent = all((c["instr32"] - c["cycles"]) & 0xFFFFFFFF == BRACKET_INSTR for c in self.calls)
        st = count_stats([c["cycles"] for c in frames])
        return {"pil": {
            "target": "qemu-system-aarch64 -M virt -cpu cortex-a53 -icount shift=0 (bare metal, build/pil/hda_fsw.elf)",
            "counter": "PMCCNTR_EL0 = instructions under -icount shift=0",
            "ticks_equal_inst_retired": bool(consistent),
            "push_frame_instr": [int(c["cycles"]) for c in frames],
            "push_frame_numbers": [int(c["number"]) for c in frames],
            "push_frame_status": [int(c["status"]) for c in frames],
            "push_frame_instr_mean": st["mean"], "push_frame_instr_p99": st["p99"],
            "push_frame_instr_max": st["max"],
            "push_frame_instr_max_frame": int(frames[st["argmax"]]["number"]) if frames else -1,
            "finish_dem_instr": int(fin[-1]) if fin else None,
            "run_haa_instr": int(haa[-1]) if haa else None,
            "calls": len(self.calls)}}


def print_counts(p: dict, file=None):
    """The PIL lines of the run's table: instructions on the emulated Cortex-A53."""
    def mi(v):
        return "-" if v is None else f"{v / 1e6:.2f} M"
    print(f"{'AArch64 instructions (PIL)':<28}{'':>12}", file=file)
    print(f"{'  push_frame mean':<28}{mi(p['push_frame_instr_mean']):>12}", file=file)
    print(f"{'  push_frame p99':<28}{mi(p['push_frame_instr_p99']):>12}", file=file)
    print(f"{'  push_frame max':<28}{mi(p['push_frame_instr_max']):>12}  (frame {p['push_frame_instr_max_frame']})",
          file=file)
    print(f"{'  finish_dem':<28}{mi(p['finish_dem_instr']):>12}", file=file)
    print(f"{'  run_haa':<28}{mi(p['run_haa_instr']):>12}", file=file)
    print(f"{'  one tick = one instruction':<28}{str(p['ticks_equal_inst_retired']):>12}", file=file)


def compare_maps(a_path, b_path) -> dict:
    """Per map: cells, cells whose bits differ, the largest difference (NaN in both counts as equal)."""
    a, b = np.load(a_path), np.load(b_path)
    out = {}
    for name in sorted(set(a.files) & set(b.files)):
        x, y = a[name], b[name]
        if x.shape != y.shape:
            out[name] = {"shape": [list(x.shape), list(y.shape)]}
            continue
        xb = x.view(np.uint8).reshape(x.size, -1) if x.dtype.kind == "f" else x.reshape(x.size, 1)
        yb = y.view(np.uint8).reshape(y.size, -1) if y.dtype.kind == "f" else y.reshape(y.size, 1)
        diff = np.any(xb != yb, axis=1)
        d = {"cells": int(x.size), "differ": int(diff.sum())}
        if diff.any() and x.dtype.kind in "fiu":
            dx = np.abs(x.astype(np.float64).ravel()[diff] - y.astype(np.float64).ravel()[diff])
            d["max_abs_diff"] = float(np.nanmax(dx)) if np.any(np.isfinite(dx)) else float("nan")
        out[name] = d
    return out


def compare_libm(host_txt, pil_txt) -> dict:
    """Per function of tests/pil/libm_probe.c: evaluations, results whose bits differ, the largest
    difference in units in the last place (of the host's result)."""
    def rows(path):
        out = []
        for ln in Path(path).read_text().splitlines():
            f = ln.split()
            if len(f) == 4:
                out.append((f[0], f[1], f[2], f[3]))
        return out
    h, p = rows(host_txt), rows(pil_txt)
    if len(h) != len(p) or any(a[:3] != b[:3] for a, b in zip(h, p)):
        raise ValueError("the two probes did not evaluate the same arguments")
    res = {}
    for (name, _, _, rh), (_, _, _, rp) in zip(h, p):
        d = res.setdefault(name, {"n": 0, "differ": 0, "max_ulp": 0.0})
        d["n"] += 1
        if rh != rp:
            a = struct.unpack(">d", bytes.fromhex(rh))[0]
            b = struct.unpack(">d", bytes.fromhex(rp))[0]
            d["differ"] += 1
            d["max_ulp"] = max(d["max_ulp"], abs(a - b) / float(np.spacing(abs(a))))
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m sil.flight.pil", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("compare", help="compare the maps.npz of two runs bit for bit")
    c.add_argument("a")
    c.add_argument("b")
    sub.add_parser("check", help="say whether the PIL path can run here")
    lm = sub.add_parser("libm", help="compare the libm probes of the host and the image (make pil-libm)")
    lm.add_argument("host")
    lm.add_argument("pil")
    args = p.parse_args(argv)
    if args.cmd == "check":
        reason = unavailable_reason()
        print("pil: ready" if reason is None else f"pil: {reason}")
        return 0 if reason is None else 1
    if args.cmd == "libm":
        for name, d in compare_libm(args.host, args.pil).items():
            print(f"{name:<6} {d['n']:>6} evaluations, {d['differ']:>5} differ ({100.0 * d['differ'] / d['n']:.2f} %), "
                  f"max {d['max_ulp']:.0f} ulp")
        return 0
    res = compare_maps(args.a, args.b)
    same = True
    for name, d in res.items():
        print(f"{name:<12} {d}")
        same = same and d.get("differ", 1) == 0
    print("bit-identical" if same else "DIFFERENT")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
