"""FswClient: run build/host/hda_fsw on a pseudo-terminal and talk to it over the serial link
(COBS + space packets) or the CAN link (SLCAN + ISO-TP, python-can `slcan` + can-isotp).

    with FswClient(link="serial") as fsw:            # or link="can"
        fsw.configure({"sensor": {...}, "grid": {...}})
        pose = fsw.push_frame(number, time_s, ranges_m, prior)   # pose telemetry dict
        fsw.finish_dem()
        sites = fsw.run_haa({"radius_m": 1.0, ...})             # sites dict
        dem = fsw.download_map("dem")                           # numpy (rows, cols)
        counters = fsw.status()["counters"]

The pty buffers ~18 KiB per direction, so a reader thread drains the FSW side all the time
while the caller writes. Every telecommand waits for its ACK (matched by sequence count);
the telemetry that came before the ACK is returned with it. REJECT events are collected in
FswClient.rejects."""
import os
import queue
import subprocess
import threading
import time
import tty
from pathlib import Path

import numpy as np

from ..interface import MAP_NAMES, Flight
from ..quantise import default_scale
from . import cobs, msg, spp
from .errors import LinkError, ERR_TIMEOUT, ERR_IO

REPO = Path(__file__).resolve().parents[3]
# HDA_FSW: another build of the application (make test SAN=1 points it at build/san/hda_fsw)
DEFAULT_EXE = Path(os.environ.get("HDA_FSW", REPO / "build" / "host" / "hda_fsw"))
CAN_ID_TC = 0x6A0
CAN_ID_TM = 0x6A8

# Every wait below ends on an event (a packet, an ACK, a flow control); the timeouts only tell a dead
# peer from a slow one. A slow build or a loaded machine stretches the time between events, so all of
# them are multiplied by HDA_TIMEOUT_SCALE (`make test SAN=1` sets 4; default 1): a test's outcome does
# not depend on how busy the machine is, only how long a genuine failure takes to report.
TIMEOUT_SCALE = max(1.0, float(os.environ.get("HDA_TIMEOUT_SCALE") or 1.0))
# the harness's ISO-TP N_Bs / N_Cr (waiting for the FSW's flow control, for its consecutive frames): the
# FSW answers a first frame only after the command before it has run (a CONFIGURE at 1024 x 1024 takes
# seconds under the sanitizers)
ISOTP_TIMEOUT_MS = int(15000 * TIMEOUT_SCALE)
# the FSW's own N_Cr / N_Bs in the SIL (its --isotp-timeout, at most 60000 ms): python-can's flow
# control and consecutive frames can lag on a loaded host
FSW_ISOTP_TIMEOUT_MS = min(60000, int(10000 * TIMEOUT_SCALE))


def scaled(seconds):
    """A failure-detection timeout in seconds, stretched by HDA_TIMEOUT_SCALE."""
    return float(seconds) * TIMEOUT_SCALE


class _SerialTransport:
    def __init__(self, fd, on_packet):
        # The reader owns a duplicate of the master fd and closes it itself when it ends. Reading the
        # caller's fd number instead let a reader that was late to stop read from the NEXT client's
        # pty once os.openpty() had handed out the same number again: it stole that client's first
        # telemetry (under load, the CAN fixture of test_link_e2e lost its first flow control).
        self.fd = os.dup(fd)
        self.on_packet = on_packet
        self.deframer = cobs.Deframer()
        self.stop = False
        self.bytes_in = 0
        self.thread = threading.Thread(target=self._reader, daemon=True)
        self.thread.start()

    def _reader(self):
        try:
            while not self.stop:
                try:
                    data = os.read(self.fd, 65536)
                except OSError:
                    break
                if not data:
                    break
                self.bytes_in += len(data)
                for pkt in self.deframer.feed(data):
                    self.on_packet(pkt)
        finally:
            os.close(self.fd)

    def write(self, data):
        view = memoryview(data)
        while view:
            n = os.write(self.fd, view)
            view = view[n:]

    def send_packet(self, pkt):
        self.write(self.wire_bytes(pkt))

    @staticmethod
    def wire_bytes(pkt):
        """The bytes of one packet on the serial line (a delimiter, then the COBS frame)."""
        return b"\x00" + cobs.frame(pkt)

    def close(self):
        self.stop = True


class _CanTransport:
    def __init__(self, fd, on_packet, fd_mode=True, tc_id=CAN_ID_TC, tm_id=CAN_ID_TM):
        # the CAN link's own dependencies (python-can, can-isotp, pyserial): loaded only for a CAN link
        import can
        import isotp
        import serial
        if "sil.flight.link" not in serial.protocol_handler_packages:
            serial.protocol_handler_packages.append("sil.flight.link")
        self.can = can
        self.on_packet = on_packet
        self.fd_mode = fd_mode
        self.tc_id, self.tm_id = tc_id, tm_id
        from .slcan_fast import FastSlcanBus
        # python-can's slcan bus, with a buffered line reader (slcan_fast.py: its own reads the pty a
        # byte at a time)
        if fd_mode:
            timing = can.BitTimingFd(f_clock=80_000_000, nom_brp=1, nom_tseg1=63, nom_tseg2=16, nom_sjw=16,
                                     data_brp=1, data_tseg1=11, data_tseg2=4, data_sjw=4)
            self.bus = FastSlcanBus(channel="hdafd://%d" % fd, sleep_after_open=0, timing=timing)
        else:
            self.bus = FastSlcanBus(channel="hdafd://%d" % fd, sleep_after_open=0, bitrate=1_000_000)
        params = dict(stmin=0, blocksize=0, tx_data_length=64 if fd_mode else 8, max_frame_size=spp.MAX_PACKET + 64,
                      can_fd=fd_mode, bitrate_switch=fd_mode, tx_padding=0xCC, rx_flowcontrol_timeout=ISOTP_TIMEOUT_MS,
                      rx_consecutive_frame_timeout=ISOTP_TIMEOUT_MS, blocking_send=False)
        addr = isotp.Address(isotp.AddressingMode.Normal_11bits, txid=tc_id, rxid=tm_id)
        self.errors = []
        self.stack = isotp.CanStack(self.bus, address=addr, params=params, error_handler=self.errors.append,
                                    read_timeout=0.005)
        self.stack.start()
        self.stop = False
        self.thread = threading.Thread(target=self._reader, daemon=True)
        self.thread.start()

    def _reader(self):
        while not self.stop:
            try:
                data = self.stack.recv(block=True, timeout=0.05)
            except Exception:  # noqa: BLE001 - stack stopped
                break
            if data is not None:
                self.on_packet(bytes(data))

    def send_packet(self, pkt):
        # can-isotp queues; wait until it has gone out so packets keep their order and timing
        self.stack.send(bytes(pkt))
        t0 = time.monotonic()
        while self.stack.transmitting() and time.monotonic() - t0 < scaled(30.0):
            time.sleep(0.0005)

    def send_frame(self, arb_id, data, fd=None):
        """One raw CAN frame (for fault injection)."""
        fd = self.fd_mode if fd is None else fd
        self.bus.send(self.can.Message(arbitration_id=arb_id, data=bytes(data), is_extended_id=False, is_fd=fd,
                                       bitrate_switch=fd))

    def write(self, data):
        self.bus.serialPortOrig.write(bytes(data))

    def close(self):
        self.stop = True
        try:
            self.stack.stop()
        finally:
            self.bus.shutdown()


class FswClient(Flight):
    """hda_fsw over a pseudo-terminal. link: 'serial' or 'can' (SLCAN + ISO-TP, CAN FD unless can_fd=False)."""

    def __init__(self, link="serial", exe=None, can_fd=True, timeout=20.0, stderr=None, isotp_timeout_ms=None):
        if link not in ("serial", "can"):
            raise ValueError("link must be 'serial' or 'can'")
        exe = Path(exe) if exe else DEFAULT_EXE
        if not exe.exists():
            raise FileNotFoundError("%s not built (make app)" % exe)
        self.link = link
        self.timeout_s = float(timeout)     # as given
        self.timeout = scaled(timeout)      # as waited for
        if isotp_timeout_ms is None:
            isotp_timeout_ms = FSW_ISOTP_TIMEOUT_MS
        self.seq = 0
        self.rx = queue.Queue()
        self.rejects = []
        self.bad_tm = 0
        self.master, self.slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(self.slave)  # no echo / line discipline before hda_fsw sets its side raw
        path = os.ttyname(self.slave)
        args = [str(exe), "--link", ("serial:" if link == "serial" else "slcan:") + path, "--quiet"]
        # HDA_FSW_PARTS=N: hda_fsw splits each frame and the DEM finish over N threads (--parts; the same maps,
        # docs/algorithms.md, Parts)
        parts = os.environ.get("HDA_FSW_PARTS", "")
        if parts and int(parts) > 1:
            args += ["--parts", str(int(parts))]
        if link == "can" and not can_fd:
            args.append("--can-classic")
        if link == "can":
            # python-can reads the pty a byte at a time: on a loaded host its flow-control
            # frames can take longer than a flight N_Bs of 1 s
            args += ["--isotp-timeout", str(int(isotp_timeout_ms))]
        self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=stderr if stderr is not None else subprocess.DEVNULL)
        if link == "serial":
            self.tr = _SerialTransport(self.master, self._on_packet)
        else:
            self.tr = _CanTransport(self.master, self._on_packet, fd_mode=can_fd)
        self.closed = False

    # ------------------------------------------------------------ plumbing
    def _on_packet(self, pkt):
        try:
            h, body = spp.decode(pkt)
        except LinkError:
            self.bad_tm += 1
            return
        if h.apid == msg.REJECT:
            self.rejects.append(msg.decode_reject(body))
        self.rx.put((h.apid, h.seq_count, body))

    def next_seq(self):
        s = self.seq
        self.seq = (self.seq + 1) % spp.SEQ_MOD
        return s

    def packet(self, apid, body=b"", seq=None):
        """Encoded TC packet (advances the sequence count unless seq is given)."""
        return spp.encode(spp.TYPE_TC, apid, self.next_seq() if seq is None else seq, body)

    def send_packet(self, pkt):
        self.tr.send_packet(pkt)

    def transact(self, apid, body=b"", timeout=None, check=True):
        """Send one TC, wait for its ACK. Returns (ack, [(apid, body), ...] telemetry before it)."""
        seq = self.seq
        self.send_packet(self.packet(apid, body))
        return self.wait_ack(apid, seq, timeout, check)

    def _next_tm(self, deadline, missing):
        """The next telemetry packet (apid, body) before deadline (time.monotonic). LinkError(ERR_TIMEOUT,
        missing) once it has passed, LinkError(ERR_IO) when hda_fsw exited."""
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise LinkError(ERR_TIMEOUT, missing)
            try:
                a, _, body = self.rx.get(timeout=min(left, 0.5))
            except queue.Empty:
                if self.proc.poll() is not None:
                    raise LinkError(ERR_IO, "hda_fsw exited with %s" % self.proc.returncode) from None
                continue
            return a, body

    def wait_ack(self, apid, seq, timeout=None, check=True):
        deadline = time.monotonic() + (scaled(timeout) if timeout else self.timeout)
        tms = []
        while True:
            a, body = self._next_tm(deadline, "no ACK for APID 0x%03X seq %d" % (apid, seq))
            if a == msg.ACK:
                ack = msg.decode_ack(body)
                if ack["apid"] == apid and ack["seq"] == seq:
                    if check and ack["status"] < 0:
                        raise LinkError(ack["status"], "APID 0x%03X" % apid)
                    return ack, tms
                continue
            tms.append((a, body))

    def wait_reject(self, timeout=5.0):
        """The next REJECT event (a dict), skipping other telemetry."""
        deadline = time.monotonic() + scaled(timeout)
        while time.monotonic() < deadline:
            try:
                a, _, body = self.rx.get(timeout=0.1)
            except queue.Empty:
                continue
            if a == msg.REJECT:
                return msg.decode_reject(body)
        raise LinkError(ERR_TIMEOUT, "no REJECT")

    def send_bytes(self, data):
        """Raw bytes onto the link (a serial line: framed packets, possibly corrupted)."""
        self.tr.write(data)

    def wire_bytes(self, pkt):
        """The bytes of one packet on this link's line (serial only)."""
        if self.link != "serial":
            raise ValueError("raw line bytes are the serial link's")
        return self.tr.wire_bytes(pkt)

    def alive(self):
        """The flight process still runs."""
        return self.proc.poll() is None

    def sync(self, timeout=None):
        """Send a STATUS request and return every telemetry packet (apid, body) before its ACK, ACKs of
        other commands included. Raises LinkError on a timeout (the FSW stopped answering)."""
        seq = self.seq
        self.send_packet(self.packet(msg.STATUS_REQUEST))
        deadline = time.monotonic() + (timeout or self.timeout)
        out = []
        while True:
            a, body = self._next_tm(deadline, "no STATUS ACK (seq %d): hda_fsw not answering" % seq)
            if a == msg.ACK:
                ack = msg.decode_ack(body)
                if ack["apid"] == msg.STATUS_REQUEST and ack["seq"] == seq:
                    return out
            out.append((a, body))

    def command(self, apid, body):
        """Send one TC and return its ACK status, or the REJECT reason if it was rejected."""
        seq = self.seq
        self.send_packet(self.packet(apid, body))
        code = None
        for a, b in self.sync(timeout=max(self.timeout, 60.0)):
            if a == msg.ACK:
                ack = msg.decode_ack(b)
                if ack["apid"] == apid and ack["seq"] == seq:
                    code = ack["status"]
            elif a == msg.REJECT and code is None:
                rej = msg.decode_reject(b)
                if rej["seq"] == seq:
                    code = rej["reason"]
        if code is None:
            raise LinkError(ERR_TIMEOUT, "no answer to APID 0x%03X" % apid)
        return code

    def drain(self):
        while True:
            try:
                self.rx.get_nowait()
            except queue.Empty:
                return

    # ------------------------------------------------------------ commands
    def configure(self, cfg=None):
        ack, _ = self.transact(msg.CONFIGURE, msg.encode_config(cfg))
        return ack

    def reset(self):
        return self.transact(msg.RESET, msg.encode_reset())[0]

    @staticmethod
    def frame_packets_bodies(number, time_s, ranges, prior, flags=None, fmt=msg.RANGE_U16, scale=None, chunks=1):
        """FRAME bodies for one frame, split by rows so each fits a packet (the one row chunking of the
        harness). chunks > 1: a frame that fits one packet is sent as that many row chunks instead."""
        ranges = np.asarray(ranges)
        rows, cols = ranges.shape
        if fmt != msg.RANGE_F32 and scale is None:
            scale = default_scale(ranges, fmt)
        es = 2 if fmt == msg.RANGE_U16 else 4
        per_row = cols * (es + (1 if flags is not None else 0))
        rpp = max(1, (spp.MAX_BODY - msg.FRAME_HDR_LEN) // per_row)
        if chunks > 1 and rpp >= rows:
            rpp = max(1, -(-rows // chunks))
        fl = None if flags is None else np.asarray(flags, dtype=np.uint8).reshape(rows, cols)
        bodies = []
        for r0 in range(0, rows, rpp):
            r1 = min(rows, r0 + rpp)
            bodies.append(msg.encode_frame(number, time_s, ranges[r0:r1], prior,
                                           None if fl is None else fl[r0:r1], fmt, scale, row0=r0, nrows=r1 - r0,
                                           total_rows=rows))
        return bodies

    def frame_packets(self, number, time_s, ranges, prior, flags=None, fmt=msg.RANGE_U16, scale=None, chunks=1):
        """The FRAME telecommand packets of one frame, each with its sequence count (advanced), not sent."""
        return [self.packet(msg.FRAME, b)
                for b in self.frame_packets_bodies(number, time_s, ranges, prior, flags, fmt, scale, chunks)]

    def push_frame(self, number, time_s, ranges, prior, flags=None, fmt=msg.RANGE_U16, scale=None):
        """Send one frame (ranges in metres, rows x cols, quantised to fmt's counts with default_scale unless
        scale is given; prior pose dict {'t','q'} or 7-tuple). Returns the pose telemetry dict (its 'status'
        is the hda_push_frame status; no exception on a frame error)."""
        pose = None
        for body in self.frame_packets_bodies(number, time_s, ranges, prior, flags, fmt, scale):
            ack, tms = self.transact(msg.FRAME, body, check=False)
            for a, b in tms:
                if a == msg.POSE:
                    pose = msg.decode_pose(b)
            if ack["status"] < 0 and pose is None:
                raise LinkError(ack["status"], "frame %d" % number)
        if pose is None:
            raise LinkError(ERR_TIMEOUT, "no pose telemetry for frame %d" % number)
        return pose

    def finish_dem(self):
        return self.transact(msg.FINISH_DEM, b"", timeout=max(self.timeout_s, 60.0))[0]

    def finish(self):
        """The flight interface's finish (sil/flight/interface.py): FINISH_DEM; the ANCHOR telemetry before its
        ACK (the map frame against its anchor, as sil.flight.binding.reanchor_dict without cov), None without."""
        ack, tms = self.transact(msg.FINISH_DEM, b"", timeout=max(self.timeout_s, 60.0))
        anchor = None
        for a, b in tms:
            if a == msg.ANCHOR:
                anchor = msg.decode_anchor(b)
                anchor.pop("cov")
        return anchor

    def run_haa(self, params=None):
        ack, tms = self.transact(msg.RUN_HAA, msg.encode_haa(params), timeout=max(self.timeout_s, 60.0),
                                 check=False)
        sites = None
        for a, b in tms:
            if a == msg.SITES:
                sites = msg.decode_sites(b)
        if ack["status"] < 0:
            raise LinkError(ack["status"], "run_haa")
        return sites

    def load_dem(self, dem, hits=None):
        dem = np.asarray(dem, dtype=np.float32)
        rows, cols = dem.shape
        per_row = cols * (4 + (2 if hits is not None else 0))
        rpp = max(1, (spp.MAX_BODY - 12) // per_row)
        ack = None
        for r0 in range(0, rows, rpp):
            r1 = min(rows, r0 + rpp)
            body = msg.encode_load_dem(dem[r0:r1], None if hits is None else np.asarray(hits)[r0:r1], r0, rows)
            ack, _ = self.transact(msg.LOAD_DEM, body)
        return ack

    def download_map(self, name, tile_bytes=0):
        """'dem', 'dem_raw', 'confidence', 'class', 'safe' -> numpy array (rows, cols), native byte order."""
        mid = msg.MAP_NAMES[name] if isinstance(name, str) else int(name)
        # a 1024 x 1024 float map is 4 MiB: over the SLCAN pty (hex text, python-can reading a byte at a
        # time) that is minutes, so the CAN link waits longer for the ACK that ends the stream
        wait = max(self.timeout_s, 60.0 if self.link == "serial" else 900.0)
        ack, tms = self.transact(msg.MAP_REQUEST, msg.encode_map_request(mid, msg.ALL_TILES, tile_bytes),
                                 timeout=wait)
        out = None
        got = 0
        for a, b in tms:
            if a != msg.MAP_TILE:
                continue
            t = msg.decode_map_tile(b)
            if out is None:
                out = np.zeros((t["rows"], t["cols"]), dtype=np.dtype(msg.MAP_DTYPE[mid]).newbyteorder("="))
            out[t["row0"]:t["row0"] + t["nrows"]] = t["data"]
            got += 1
        if out is None or got != ack["info"]:
            raise LinkError(ERR_TIMEOUT, "map %s: %d of %d tiles" % (name, got, ack["info"]))
        return out

    def maps(self):
        """The flight interface's maps: every map downloaded, {name: array}."""
        return {name: self.download_map(name) for name in MAP_NAMES}

    def status(self):
        ack, tms = self.transact(msg.STATUS_REQUEST)
        for a, b in tms:
            if a == msg.STATUS:
                return msg.decode_status(b)
        raise LinkError(ERR_TIMEOUT, "no status telemetry")

    def close(self, timeout=5.0):
        if self.closed:
            return
        self.closed = True
        try:
            if self.proc.poll() is None:
                try:
                    self.transact(msg.SHUTDOWN, timeout=timeout)
                except LinkError:
                    pass
                timeout = scaled(timeout)
                try:
                    self.proc.wait(timeout=timeout)
                except subprocess.TimeoutExpired:
                    self.proc.terminate()
                    try:
                        self.proc.wait(timeout=timeout)
                    except subprocess.TimeoutExpired:
                        self.proc.kill()
                        self.proc.wait()
        finally:
            try:
                self.tr.close()
            finally:
                for fd in (self.master, self.slave):
                    try:
                        os.close(fd)
                    except OSError:
                        pass
                # the serial reader ends on the pty's hang-up (both ends closed above) and closes its fd
                th = getattr(self.tr, "thread", None)
                if isinstance(self.tr, _SerialTransport) and th is not None:
                    th.join(timeout=scaled(5.0))
