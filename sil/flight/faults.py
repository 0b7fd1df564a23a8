"""SIL fault injection (`python -m sil run ... --faults SPEC`): FaultyFlight, a flight adapter that wraps
another (sil/flight/interface.py) and injects the faults of SPEC on their way to it.

SPEC is a comma-separated list of KIND=VALUE (docs/robustness.md section 7):

  link faults (serial / can; each frame packet independently, probability VALUE)
    ber=1e-6          bit error rate on the serial byte stream of the frame packets (serial only)
    drop=0.1          packet lost on the link (its sequence count is used: the FSW sees a gap)
    dup=0.02          packet delivered twice
    reorder=0.02      packet delivered after the next one (the next frame's, or the next row chunk)
    truncate=0.05     packet cut short on the wire
    split=4           send each frame as this many row-chunk packets (default 1: one packet a frame)
  sensor / navigation faults (all links, inproc included)
    lose=0.1          frame never sent (probability per frame)
    dead=0.05         extra dead-pixel clusters covering this share of the FPA, fixed for the run
    dead_mode=flag    flag (range 0 + DEAD flag) | noflag (range 0, no flag) | stuck (frozen first reading, no flag)
    outlier_burst=0.01  share of the FPA hit by a burst of range outliers (+-2..30 m, consecutive pixels)
    burst_p=0.5       probability of a burst per frame
    prior_jump=5.0    navigation prior jumps by this many metres (horizontal, random direction)
    prior_jump_deg=0  ... and by this many degrees (random axis)
    jump_p=0.1        probability of a jump per frame
    nan=0.01          probability per frame of a NaN / infinite field
    nan_field=any     prior | time | ranges | scale (link only) | any (cycles through them)
  configuration faults (sent before the good configuration / HAA parameters; '+'-separated)
    badcfg=zero_rows  zero_rows | zero_cols | oversize_fpa | oversize_dem | zero_dem | cell0 | cellneg |
                      cellnan | footprint | all
  seed=N              random generator of the injectors (default 1)

FaultyFlight records what it injected (FaultyFlight.injected); what the flight side reported (frame
statuses, REJECT reasons, counter deltas of STATUS) is collected in FaultyFlight.report(), which a run
writes as metrics.json's 'faults' (extra_metrics). The link faults use the link client's public
packet-level calls (frame_packets, send_packet, send_bytes, sync, command).
"""
from __future__ import annotations

import math
import types
from collections import Counter

import numpy as np

from ..sim import geometry as geo
from ..sim import lidar
from .interface import Flight
from .lib import HdaError
from .link import msg
from .link.errors import status_name
from .quantise import wire_ranges

FLOAT_KINDS = {"ber": 0.0, "drop": 0.0, "dup": 0.0, "reorder": 0.0, "truncate": 0.0, "lose": 0.0, "dead": 0.0,
               "outlier_burst": 0.0, "burst_p": 0.5, "prior_jump": 0.0, "prior_jump_deg": 0.0, "jump_p": 0.1,
               "nan": 0.0}
INT_KINDS = {"split": 1, "seed": 1}
STR_KINDS = {"dead_mode": "flag", "nan_field": "any", "badcfg": ""}
LINK_KINDS = ("ber", "drop", "dup", "reorder", "truncate")
BADCFG = ("zero_rows", "zero_cols", "oversize_fpa", "oversize_dem", "zero_dem", "cell0", "cellneg", "cellnan",
          "footprint")
NAN_FIELDS = ("prior", "time", "ranges", "scale")


def parse(spec) -> dict:
    """'ber=1e-6,drop=0.1,...' (or a dict) -> dict of every parameter (defaults filled in)."""
    out = {**FLOAT_KINDS, **INT_KINDS, **STR_KINDS}
    if isinstance(spec, dict):
        items = list(spec.items())
    else:
        items = []
        for part in (spec or "").split(","):
            part = part.strip()
            if not part:
                continue
            k, eq, v = part.partition("=")
            if not eq:
                raise ValueError("fault %r: expected KIND=VALUE" % part)
            items.append((k.strip(), v.strip()))
    for k, v in items:
        if k in FLOAT_KINDS:
            v = float(v)
            if not math.isfinite(v) or v < 0:
                raise ValueError("fault %s=%r: must be a finite number >= 0" % (k, v))
            if k not in ("prior_jump", "prior_jump_deg") and v > 1:
                raise ValueError("fault %s=%r: a probability / share in [0, 1]" % (k, v))
        elif k in INT_KINDS:
            v = int(v)
            if k == "split" and v < 1:
                raise ValueError("split must be >= 1")
        elif k in STR_KINDS:
            v = str(v)
            if k == "dead_mode" and v not in ("flag", "noflag", "stuck"):
                raise ValueError("dead_mode: flag | noflag | stuck")
            if k == "nan_field" and v not in NAN_FIELDS + ("any",):
                raise ValueError("nan_field: %s | any" % " | ".join(NAN_FIELDS))
            if k == "badcfg":
                kinds = list(BADCFG) if v == "all" else [s for s in v.split("+") if s]
                bad = [s for s in kinds if s not in BADCFG]
                if bad:
                    raise ValueError("badcfg %s: one of %s or all" % (bad, ", ".join(BADCFG)))
                v = "+".join(kinds)
        else:
            raise ValueError("unknown fault kind %r" % k)
        out[k] = v
    return out


class FaultyFlight(Flight):
    """The flight adapter inner with the faults of spec (module doc) injected, for scenario sc."""

    def __init__(self, inner, spec, sc):
        self.p = parse(spec)
        self.inner = inner
        self.link = link = inner.link
        self.sc = sc
        self.rng = np.random.default_rng(self.p["seed"])
        if link == "inproc" and any(self.p[k] > 0 for k in LINK_KINDS):
            raise ValueError("link faults (%s) need --link serial or can" % ", ".join(LINK_KINDS))
        if self.p["ber"] > 0 and link != "serial":
            raise ValueError("ber applies to the serial byte stream (--link serial)")
        if link == "inproc" and self.p["nan_field"] == "scale":
            raise ValueError("nan_field=scale needs a link")
        self.injected = Counter()
        self.log = {}                     # frame index -> {"faults": [...], "status": name}
        self.frame_status = Counter()     # hda_push_frame status of every POSE telemetry
        self.late_status = Counter()      # of the frames delivered out of order
        self.rejects = Counter()          # REJECT reasons
        self.px = Counter()               # pixel counts of the pose telemetry
        self.config_status = {}
        self.haa_status = {}
        self.served = np.zeros(sc.n_frames, bool)
        self.got = {}                     # frame index -> pose dict
        self.held = []                    # (k, packets) delayed by reorder
        self.status0 = None
        self._nan_cycle = 0
        rows, cols = int(sc.sensor["rows"]), int(sc.sensor["cols"])
        self.dead = np.zeros((rows, cols), bool)
        if self.p["dead"] > 0:
            n = rows * cols * self.p["dead"]
            s = types.SimpleNamespace(rows=rows, cols=cols, dead_frac=self.p["dead"], dead_cluster_share=1.0,
                                      dead_cluster_size=max(12, int(n / 8)))
            self.dead = lidar.make_dead_mask(s, self.rng)
            self.injected["dead_px"] = int(self.dead.sum())
        self.stuck = None

    # ------------------------------------------------------------ configure / HAA
    def _bad_configs(self, cfg):
        out = []
        for kind in filter(None, self.p["badcfg"].split("+")):
            c = {g: dict(v) for g, v in cfg.items()}
            if kind == "zero_rows":
                c["sensor"]["rows"] = 0
            elif kind == "zero_cols":
                c["sensor"]["cols"] = 0
            elif kind == "oversize_fpa":
                c["sensor"]["rows"] = c["sensor"]["cols"] = 4096
            elif kind == "oversize_dem":
                c["grid"]["rows"] = c["grid"]["cols"] = 1 << 20
            elif kind == "zero_dem":
                c["grid"]["rows"] = 0
            elif kind == "cell0":
                c["grid"]["cell"] = 0.0
            elif kind == "cellneg":
                c["grid"]["cell"] = -abs(c["grid"]["cell"])
            elif kind == "cellnan":
                c["grid"]["cell"] = float("nan")
            else:
                continue  # footprint: at the HAA
            out.append((kind, c))
        return out

    def configure(self, cfg):
        """Each invalid configuration first (its status recorded), then the good one."""
        fl = self.inner
        if self.link != "inproc":
            self.status0 = fl.status()
        for kind, c in self._bad_configs(cfg):
            self.injected["badcfg_" + kind] += 1
            code = self._attempt(fl.configure, c, msg.CONFIGURE, msg.encode_config)
            self.config_status[kind] = status_name(code)
        return fl.configure(cfg)

    def _attempt(self, call, arg, apid, encode) -> int:
        """Status code of one bad command: in-process the library's exception, over a link the
        status the flight process answers."""
        if self.link != "inproc":
            return self.inner.command(apid, encode(arg))
        try:
            call(arg)
            return 0
        except HdaError as e:
            return e.code

    def run_haa(self, params):
        fl = self.inner
        if "footprint" in self.p["badcfg"].split("+"):
            g = self.sc.meta["grid"]
            bad = dict(params, radius_m=float(max(g["rows"], g["cols"]) * g["cell"]))
            self.injected["badcfg_footprint"] += 1
            code = self._attempt(fl.run_haa, bad, msg.RUN_HAA, msg.encode_haa)
            self.haa_status["footprint"] = status_name(code)
        return fl.run_haa(params)

    def finish(self):
        return self.inner.finish()

    def maps(self):
        return self.inner.maps()

    def status(self):
        return self.inner.status()

    def alive(self):
        return self.inner.alive()

    def close(self):
        self.inner.close()

    def extra_metrics(self) -> dict:
        """The inner adapter's extra metrics and 'faults': the report (which ends with a STATUS request)."""
        return {**self.inner.extra_metrics(), "faults": self.report()}

    def _note(self, k, kind, n=1):
        self.injected[kind] += n
        if k is not None:
            self.log.setdefault(int(k), {"faults": [], "status": None})["faults"].append(kind)

    # ------------------------------------------------------------ frame content
    def frame_data(self, k, rng_m, flags, prior, t):
        """Sensor / navigation faults: (ranges m float64, flags, prior 7-tuple, time, nan_field or None)."""
        p, R = self.p, self.rng
        r = np.array(rng_m, dtype=np.float64)
        fl = np.array(flags, dtype=np.uint8)
        prior = np.array(prior, dtype=np.float64)
        if self.dead.any():
            if p["dead_mode"] == "flag":
                r[self.dead] = 0.0
                fl[self.dead] |= lidar.FLAG_DEAD | lidar.FLAG_NO_RETURN
            elif p["dead_mode"] == "noflag":
                r[self.dead] = 0.0
                fl[self.dead] = 0
            else:
                if self.stuck is None:
                    self.stuck = np.where(r > 0, r, float(np.median(r[r > 0])))
                r[self.dead] = self.stuck[self.dead]
                fl[self.dead] = 0
        if p["outlier_burst"] > 0 and R.random() < p["burst_p"]:
            n = max(1, int(round(p["outlier_burst"] * r.size)))
            start = int(R.integers(0, r.size - n + 1))
            flat = r.reshape(-1)
            mag = R.uniform(2.0, 30.0, n) * np.where(R.random(n) < 0.5, -1.0, 1.0)
            seg = flat[start:start + n]
            flat[start:start + n] = np.where(seg > 0, np.maximum(seg + mag, 1.5), seg)
            fl.reshape(-1)[start:start + n] &= ~np.uint8(lidar.FLAG_NO_RETURN)
            self._note(k, "outlier_burst_frames")
            self.injected["outlier_px"] += int(np.sum(seg > 0))
        if (p["prior_jump"] > 0 or p["prior_jump_deg"] > 0) and R.random() < p["jump_p"]:
            a = R.uniform(0, 2 * math.pi)
            prior[:3] += p["prior_jump"] * np.array([math.cos(a), math.sin(a), 0.0])
            if p["prior_jump_deg"] > 0:
                dq = geo.quat_from_axis_angle(R.standard_normal(3), math.radians(p["prior_jump_deg"]))
                q = geo.quat_mul(dq, prior[3:])
                prior[3:] = q / np.linalg.norm(q)
            self._note(k, "prior_jump_frames")
        nan_field = None
        if p["nan"] > 0 and R.random() < p["nan"]:
            fields = NAN_FIELDS if self.link != "inproc" else NAN_FIELDS[:3]
            if p["nan_field"] == "any":
                nan_field = fields[self._nan_cycle % len(fields)]
                self._nan_cycle += 1
            else:
                nan_field = p["nan_field"]
            bad = [float("nan"), float("inf"), -float("inf")][int(R.integers(3))]
            if nan_field == "prior":
                prior[int(R.integers(7))] = bad
            elif nan_field == "time":
                t = bad
            elif nan_field == "ranges":
                m = R.random(r.shape) < 0.1
                r[m] = bad
            self._note(k, "nan_" + nan_field)
        return r, fl, tuple(prior), t, nan_field

    # ------------------------------------------------------------ frames
    def lose(self, k):
        if self.p["lose"] > 0 and self.rng.random() < self.p["lose"]:
            self._note(k, "lose")
            return True
        return False

    def push_frame(self, number, time_s, ranges_m, prior, flags=None):
        """One frame with its faults. A frame that gets no pose back (lost, dropped, rejected, or delayed)
        answers its prior with status and reg_status -1 (settle replaces it at the end)."""
        k = int(number) - 1
        prior = tuple(prior)
        none = {"t": prior[:3], "q": prior[3:], "reg_status": -1, "status": -1}
        if self.lose(k):
            return none
        r, flg, prior_f, t, nan_field = self.frame_data(k, ranges_m, flags, prior, time_s)
        if self.link == "inproc":
            out = self._push_inproc(k, r, flg, prior_f, t, nan_field)
        else:
            out = self._push_link(k, r, flg, prior_f, t, nan_field)
        return out or none

    def _push_inproc(self, k, r, flg, prior, t, nan_field):
        if nan_field == "ranges":  # the non-finite ranges reach the library as they are
            rf = np.where(np.isfinite(r), wire_ranges(r)[2], r).astype(np.float32)
            d = self.inner.push_frame(k + 1, float(t), rf, prior, flg, fmt=msg.RANGE_F32)
        else:
            d = self.inner.push_frame(k + 1, float(t), r, prior, flg)
        return self._record(k, d)

    def _record(self, k, d, late=False):
        (self.late_status if late else self.frame_status)[status_name(d["status"])] += 1
        if k in self.log:
            self.log[k]["late_status" if late else "status"] = status_name(d["status"])
            self.log[k]["reg_status"] = int(d.get("reg_status", 0))
        for key in ("px_used", "px_flagged", "px_no_return", "px_off_dem", "px_outlier"):
            self.px[key] += int(d.get(key, 0))
        if d["status"] < 0 or not all(math.isfinite(v) for v in tuple(d["t"]) + tuple(d["q"])):
            return None
        self.served[k] = True
        return d

    def _push_link(self, k, r, flg, prior, t, nan_field):
        p, R = self.p, self.rng
        counts, scale, rngf = wire_ranges(r)
        fmt, data = msg.RANGE_U16, counts
        if nan_field == "ranges":
            fmt, data, scale = msg.RANGE_F32, np.where(np.isfinite(r), rngf, r).astype(np.float32), None
        elif nan_field == "scale":
            scale = [float("nan"), float("inf")][int(self.rng.integers(2))]
        pkts = self.inner.frame_packets(k + 1, t, data, prior, flg, fmt, scale, chunks=p["split"])
        if not any(p[x] > 0 for x in LINK_KINDS) and not self.held:
            return self._send_and_sync([(k, pk) for pk in pkts], k)
        wire = []   # (k, packet) in send order
        for pk in pkts:
            if p["drop"] > 0 and R.random() < p["drop"]:
                self._note(k, "drop")
                continue
            if p["truncate"] > 0 and R.random() < p["truncate"]:
                pk = pk[:int(R.integers(1, len(pk)))]
                self._note(k, "truncate")
            if p["reorder"] > 0 and R.random() < p["reorder"]:
                self._note(k, "reorder")
                self.held.append((k, pk))
                continue
            wire.append((k, pk))
            if self.held:
                wire += self.held   # a delayed packet goes out after the next one
                self.held = []
            if p["dup"] > 0 and R.random() < p["dup"]:
                self._note(k, "dup")
                wire.append((k, pk))
        return self._send_and_sync(wire, k)

    def _send_and_sync(self, wire, k):
        """Send the packets (with byte errors on the serial stream), then a STATUS request: every
        telemetry packet before its ACK is this frame's (the FSW answers in order)."""
        fl = self.inner
        for kk, pk in wire:
            if self.p["ber"] > 0:
                fl.send_bytes(self._ber(kk, fl.wire_bytes(pk)))
            else:
                fl.send_packet(pk)
        out = None
        for apid, body in fl.sync():
            if apid == msg.POSE:
                d = msg.decode_pose(body)
                kk = int(d["number"]) - 1
                late = kk != k
                r = self._record(kk, d, late=late)
                if kk == k:
                    out = r
                elif r is not None:
                    self.got[kk] = r
            elif apid == msg.REJECT:
                self.rejects[status_name(msg.decode_reject(body)["reason"])] += 1
        return out

    def _ber(self, k, data):
        nbits = 8 * len(data)
        nflip = int(self.rng.binomial(nbits, self.p["ber"]))
        if nflip == 0:
            return data
        b = bytearray(data)
        for pos in self.rng.choice(nbits, size=nflip, replace=False):
            b[pos // 8] ^= 1 << (pos % 8)
        self.injected["ber_bits"] += nflip
        self._note(k, "ber_packets")
        return bytes(b)

    def settle(self, poses_out):
        """After the frame loop: delayed packets still held go out; fill the pose of every frame that
        got no pose back with its prior carried by the nearest served frame's correction."""
        if self.held and self.link != "inproc":
            wire, self.held = self.held, []
            self._send_and_sync(wire, -1)
        sc = self.sc
        served = np.flatnonzero(self.served)
        for k in range(sc.n_frames):
            if self.served[k] and k not in self.got:
                continue
            if k in self.got:
                poses_out[k, :3], poses_out[k, 3:] = self.got[k]["t"], self.got[k]["q"]
                continue
            pp, pq = np.asarray(sc.prior_pos[k], float), np.asarray(sc.prior_quat[k], float)
            if served.size:
                j = int(served[np.argmin(np.abs(served - k))])
                dq = geo.quat_mul(poses_out[j, 3:], geo.quat_conj(np.asarray(sc.prior_quat[j], float)))
                pq = geo.quat_mul(dq, pq)
                pp = pp + (poses_out[j, :3] - np.asarray(sc.prior_pos[j], float))
            poses_out[k, :3], poses_out[k, 3:] = pp, pq / np.linalg.norm(pq)
        return poses_out

    def report(self) -> dict:
        """The metrics' 'faults' section; ends with a STATUS request (the FSW must still answer)."""
        rep = {"spec": {k: v for k, v in self.p.items() if v != {**FLOAT_KINDS, **INT_KINDS, **STR_KINDS}[k]},
               "injected": dict(self.injected), "frame_status": dict(self.frame_status),
               "late_frame_status": dict(self.late_status), "rejects": dict(self.rejects),
               "pixels": dict(self.px), "config_status": self.config_status, "haa_status": self.haa_status,
               "frames_served": int(self.served.sum()), "served_frames": [int(k) for k in np.flatnonzero(self.served)], "frames_sent": int(self.sc.n_frames - self.injected["lose"]),
               "frame_log": {str(k): v for k, v in sorted(self.log.items())}}
        fl = self.inner
        if self.link == "inproc":
            rep["answering"] = fl.alive()
            return rep
        st = fl.status()
        rep["answering"] = True
        rep["last_error"] = status_name(st["last_error"])
        c0 = self.status0["counters"] if self.status0 else {}
        rep["counter_deltas"] = {k: int(v - c0.get(k, 0)) for k, v in st["counters"].items()
                                 if k.startswith(("rej_", "seq_", "tx_", "cmd_err"))}
        rep["process_alive"] = fl.alive()
        return rep
