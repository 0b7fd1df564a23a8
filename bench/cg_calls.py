#!/usr/bin/env python3
"""Per-call instruction counts from the callgrind dumps of `bench_replay --instr`.

    cg_calls.py [--suffix S] [--csv FILE] [--stages FILE] [--only LIST] DUMP...

Each dump (one per library call, labelled by bench_replay's CALLGRIND_DUMP_STATS_AT: "push_frame
<k>", "finish_dem", "run_haa") must be written with --compress-strings=no --compress-pos=no. The cost
of a call is the inclusive cost of the call line to the API function in that dump (the callee's
whole subtree; the few instructions of bench_replay between the collection toggles are left out).
Prints
    bench push_frame_instr_mean|p99|max<S> <n> instr
    bench finish_dem_instr<S> <n> instr, bench run_haa_instr<S> <n> instr
(p99: nearest rank, the ceil(0.99 n)-th smallest). Dumps of a frame split over parts
(`bench_replay --parts N`: "push_begin <k>", "push_work <k> <round> <part>", "push_step <k> <round>",
"push_end <k>") give the frame's critical path, begin + the slowest part of each round + the steps +
end, as push_frame_instr_*; those of the DEM finish split over parts ("finish_begin", "finish_work
<round> <part>", "finish_step <round>", "finish_end") its critical path as finish_dem_instr (all parts'
instructions and the serial part on stderr), and
    bench push_frame_instr_total_mean<S> (all parts' instructions) and
    bench push_frame_instr_serial_mean<S> (begin, steps and end: prediction, the 6 x 6 solves, the
    tallies, the template refresh);
--only keeps those names (comma-separated,
without the suffix). --csv: per frame "frame,push_frame_instr,<stage>..." with the inclusive
count of each stage function (STAGES below, those present in the profile). --stages: a text table
of the functions with the largest inclusive cost per call of each API function.
Stdlib only (no numpy): it runs before `make setup` too.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from collections import defaultdict

API = {"push_frame": "hda_push_frame", "finish_dem": "hda_finish_dem", "run_haa": "hda_run_haa",
       "push_begin": "hda_push_begin", "push_work": "hda_push_work", "push_step": "hda_push_step",
       "push_end": "hda_push_end", "finish_begin": "hda_finish_begin", "finish_work": "hda_finish_work",
       "finish_step": "hda_finish_step", "finish_end": "hda_finish_end"}
# Stage functions reported per frame in the CSV when the profile has them: inclusive costs from the
# call graph (functions not inlined) ...
STAGES = ["hda_reg_register", "hda_sr_bp_pixels", "hda_sr_bp_splat", "hda_reg_refresh", "hda_sr_finish",
          "hda_haa_run"]
# ... and by source function (own lines with inlined code, plus the calls made from them; see --stages)
SRC_STAGES = ["build_template", "build_pyramid", "accumulate", "sample_level", "splat", "pixel_footprint",
              "pixel_pass"]

_TRIG = re.compile(r"^desc: Trigger: Client Request: (.*)$")
_DEF = re.compile(r"^(?!typedef|struct|enum|union|return|if|for|while|else|switch|#)[A-Za-z_][\w \t\*]*?\b([A-Za-z_]\w*)\s*\([^;]*$")


class SourceMap:
    """(file, line) -> the C function whose definition encloses the line (top-level definitions at
    column 0; a line belongs to the last definition above it). Used to attribute inlined code."""

    def __init__(self, root):
        self.root = root
        self.cache = {}

    def func(self, file, line):
        import bisect
        import os
        if file not in self.cache:
            starts, names = [], []
            path = file if os.path.isabs(file) else os.path.join(self.root, file)
            if file.endswith(".c") and os.path.isfile(path):
                with open(path, encoding="utf-8", errors="replace") as f:
                    for no, text in enumerate(f, 1):
                        m = _DEF.match(text)
                        if m:
                            starts.append(no)
                            names.append(m.group(1))
            self.cache[file] = (starts, names)
        starts, names = self.cache[file]
        if not starts:
            return None
        i = bisect.bisect_right(starts, line) - 1
        return names[i] if i >= 0 else None


def parse_dump(path):
    """(label, totals, inclusive cost by function, self cost by function, calls by function,
    cost by (source file, line): self costs and the costs of the calls made from that line)."""
    label, totals = None, None
    incl = defaultdict(int)
    self_c = defaultdict(int)
    ncalls = defaultdict(int)
    by_line = defaultdict(int)
    fn = None
    fl = cur = None
    callee = None
    pending = False  # the next cost line is the cost of a call to callee
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            c = line[0] if line else ""
            if c.isdigit() or c == "+" or c == "-":
                parts = line.split()
                if pending:
                    v = int(parts[1])
                    if callee != fn:
                        incl[callee] += v
                        by_line[(cur, int(parts[0]))] += v
                    pending = False
                elif fn is not None and len(parts) > 1:
                    self_c[fn] += int(parts[1])
                    by_line[(cur, int(parts[0]))] += int(parts[1])
                continue
            if line.startswith("fl="):
                fl = cur = line[3:].strip()
            elif line.startswith("fi=") or line.startswith("fe="):
                cur = line[3:].strip()
            elif line.startswith("fn="):
                fn = line[3:].strip()
                cur = fl
                pending = False
            elif line.startswith("cfn="):
                callee = line[4:].strip()
            elif line.startswith("calls="):
                pending = True
                if callee != fn:
                    ncalls[callee] += int(line[6:].split()[0])
            elif line.startswith("totals:"):
                totals = int(line.split()[1])
            elif line.startswith("desc: Trigger"):
                m = _TRIG.match(line.rstrip("\n"))
                if m:
                    label = m.group(1).strip()
    return label, totals, incl, self_c, ncalls, by_line


def p99(vals):
    s = sorted(vals)
    return s[max(1, math.ceil(0.99 * len(s))) - 1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dumps", nargs="+")
    ap.add_argument("--suffix", default="")
    ap.add_argument("--csv")
    ap.add_argument("--stages")
    ap.add_argument("--only", default="")
    ap.add_argument("--src", default=".", help="source root for the by-source-function table")
    a = ap.parse_args(argv)
    push = {}          # frame index -> (cost, incl dict)
    other = {}         # "finish_dem" / "run_haa" -> (cost, incl dict)
    totals_sum = 0
    parts = {}         # frame index -> [(what, "stage part", rec)] of a frame split over parts
    serial = {}        # frame index -> begin + end of a frame split over parts
    total = {}         # frame index -> all its calls
    fparts = []        # (what, "round part", rec) of the DEM finish split over parts
    smap = SourceMap(a.src)
    for p in a.dumps:
        label, totals, incl, self_c, ncalls, by_line = parse_dump(p)
        if label is None:
            continue  # the final dump at exit (nothing collected)
        what, _, idx = label.partition(" ")
        if what not in API:
            continue
        fn = API[what]
        if fn not in incl:
            print(f"cg_calls: {p}: no call to {fn} in dump '{label}'", file=sys.stderr)
            return 1
        totals_sum += totals or 0
        srcf = defaultdict(int)
        for (file, ln), v in by_line.items():
            name = smap.func(file, ln) if file else None
            if name is not None:
                srcf[f"{name} ({file.rsplit('/', 1)[-1]})"] += v
        rec = (incl[fn], incl, ncalls, srcf)
        if what == "push_frame":
            push[int(idx)] = rec
        elif what.startswith("finish_") and what != "finish_dem":
            fparts.append((what, idx, rec))
        elif what in ("push_begin", "push_work", "push_step", "push_end"):
            f_, _, rest = idx.partition(" ")
            parts.setdefault(int(f_), []).append((what, rest, rec))
        else:
            other[what] = rec
    for k, calls in parts.items():
        # the critical path: begin + the slowest part of each stage + end; its profile sums every call
        worst = defaultdict(int)
        ser = tot = 0
        incl_sum, nc_sum, src_sum = defaultdict(int), defaultdict(int), defaultdict(int)
        for what, rest, rec in calls:
            tot += rec[0]
            if what == "push_work":
                stage = rest.split()[0]
                worst[stage] = max(worst[stage], rec[0])
            else:
                ser += rec[0]
            for d, dst in ((rec[1], incl_sum), (rec[2], nc_sum), (rec[3], src_sum)):
                for name, v in d.items():
                    dst[name] += v
        push[k] = (ser + sum(worst.values()), incl_sum, nc_sum, src_sum)
        serial[k] = ser
        total[k] = tot
    if fparts:
        # the finish's critical path: begin + the slowest part of each round + the steps + end
        worst = defaultdict(int)
        ser = tot = 0
        incl_sum, nc_sum, src_sum = defaultdict(int), defaultdict(int), defaultdict(int)
        for what, rest, rec in fparts:
            tot += rec[0]
            if what == "finish_work":
                rnd = rest.split()[0]
                worst[rnd] = max(worst[rnd], rec[0])
            else:
                ser += rec[0]
            for d, dst in ((rec[1], incl_sum), (rec[2], nc_sum), (rec[3], src_sum)):
                for name, v in d.items():
                    dst[name] += v
        other["finish_dem"] = (ser + sum(worst.values()), incl_sum, nc_sum, src_sum)
        print(f"cg_calls: finish over parts: {len(worst)} rounds, critical path {ser + sum(worst.values())}, "
              f"all parts {tot}, serial {ser} instr", file=sys.stderr)
    if not push:
        print("cg_calls: no push_frame dumps", file=sys.stderr)
        return 1
    frames = sorted(push)
    vals = [push[k][0] for k in frames]
    out = {
        "push_frame_instr_mean": sum(vals) / len(vals),
        "push_frame_instr_p99": p99(vals),
        "push_frame_instr_max": max(vals),
    }
    if parts:
        out["push_frame_instr_total_mean"] = sum(total.values()) / len(total)
        out["push_frame_instr_serial_mean"] = sum(serial.values()) / len(serial)
    for what in ("finish_dem", "run_haa"):
        if what in other:
            out[f"{what}_instr"] = other[what][0]
    keep = [s for s in a.only.split(",") if s]
    for name, v in out.items():
        if keep and name not in keep:
            continue
        print(f"bench {name}{a.suffix} {v:.0f} instr")
    kmax = max(frames, key=lambda k: push[k][0])
    print(f"cg_calls: {len(frames)} push_frame calls, max at frame {kmax}; sum of the API calls "
          f"{sum(vals) + sum(r[0] for r in other.values())} instr, sum of the dump totals {totals_sum}",
          file=sys.stderr)
    if a.csv:
        present = [s for s in STAGES if any(s in push[k][1] for k in frames)]
        src_names = {nm.split(" ")[0]: nm for k in frames for nm in push[k][3]}
        src_present = [src_names[s] for s in SRC_STAGES if s in src_names]
        with open(a.csv, "w") as f:
            f.write(",".join(["frame", "push_frame_instr"] + present +
                             ["src:" + nm.split(" ")[0] for nm in src_present]) + "\n")
            for k in frames:
                cost, incl, _, srcf = push[k]
                f.write(",".join(str(x) for x in [k, cost] + [incl.get(s, 0) for s in present] +
                                 [srcf.get(nm, 0) for nm in src_present]) + "\n")
    if a.stages:
        with open(a.stages, "w") as f:
            groups = [("push_frame", [push[k] for k in frames])] + [(w, [other[w]]) for w in other]
            for what, recs in groups:
                n = len(recs)
                tot = defaultdict(int)
                mx = defaultdict(int)
                nc = defaultdict(int)
                for cost, incl, ncalls, _ in recs:
                    for fn_, v in incl.items():
                        tot[fn_] += v
                        mx[fn_] = max(mx[fn_], v)
                        nc[fn_] += ncalls.get(fn_, 0)
                api_mean = sum(r[0] for r in recs) / n
                f.write(f"{API[what]}: {n} call(s), mean {api_mean / 1e6:.2f} M instr; inclusive cost of the "
                        f"functions under it (not inlined), per {API[what]} call\n")
                f.write(f"{'function':<40} {'mean M':>10} {'max M':>10} {'% of call':>9} {'calls/call':>10}\n")
                rows = sorted(((v, fn_) for fn_, v in tot.items() if fn_ != "main" and not fn_.startswith("0x")
                               and not fn_.startswith("__libc_start") and fn_ not in ("(below main)", "_start")),
                              reverse=True)
                for v, fn_ in rows[:30]:
                    f.write(f"{fn_:<40} {v / n / 1e6:>10.2f} {mx[fn_] / 1e6:>10.2f} "
                            f"{100.0 * v / n / api_mean:>9.1f} {nc[fn_] / n:>10.1f}\n")
                f.write("\n")
                # by source function: inlined code is attributed to the function it was written in
                stot = defaultdict(int)
                smx = defaultdict(int)
                for r in recs:
                    for name, v in r[3].items():
                        stot[name] += v
                        smx[name] = max(smx[name], v)
                f.write(f"{API[what]}: by source function (library sources only): the instructions on the "
                        f"function's own lines, inlined code included, plus the calls made from those lines; "
                        f"per call\n")
                f.write(f"{'source function':<40} {'mean M':>10} {'max M':>10} {'% of call':>9}\n")
                for v, name in sorted(((v, nm) for nm, v in stot.items()), reverse=True)[:30]:
                    f.write(f"{name:<40} {v / n / 1e6:>10.2f} {smx[name] / 1e6:>10.2f} "
                            f"{100.0 * v / n / api_mean:>9.1f}\n")
                f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
