"""SIL fault injection (sil/flight/faults.py, docs/robustness.md section 7): one case per fault kind, mostly on the
small lunar scenario over the serial link, CAN for the packet faults it carries. Every case checks that
hda_fsw did not crash or hang (a watchdog per test; the client's timeouts), that the fault was absorbed or
rejected with its own code / counter, and that the next good packet was served (the STATUS request that
ends each faulted run, and the frames after each fault). Plus the headline case on the default scenario."""
from __future__ import annotations

import signal

import pytest

from sil.flight import faults as flt
from sil import run
from sil.flight.inproc import InprocFlight

WATCHDOG_S = 120


@pytest.fixture(autouse=True)
def watchdog():
    """Fail (instead of hanging the suite) if a case takes longer than WATCHDOG_S."""
    def fire(signum, frame):
        raise TimeoutError("fault-injection case hung for %d s" % WATCHDOG_S)
    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(WATCHDOG_S)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _run(sc, spec, link="serial", **kw):
    m = run.run_scenario(sc, link=link, progress=False, figures=False, faults=spec, **kw)
    f = m["faults"]
    assert f["answering"]
    if link != "inproc":
        assert f["process_alive"]
    return m, f


def _rej(f):
    return {k: v for k, v in f.get("counter_deltas", {}).items() if k.startswith("rej_")}


def _served_after_fault(f, n):
    """A frame after the first faulted one was served (the link and the library recovered), unless the
    only faults hit the last frames (then the closing STATUS request shows it)."""
    faulted = [int(k) for k, v in f["frame_log"].items() if v["faults"]]
    assert faulted, "nothing injected"
    later = [k for k in f["served_frames"] if k > min(faulted)]
    return bool(later) or min(faulted) == n - 1


def test_spec_parser():
    p = flt.parse("ber=1e-6,drop=0.1,dup=0.02,reorder=0.02,truncate=0.05,lose=0.1,dead=0.05,outlier_burst=0.01,"
                  "prior_jump=5.0,nan=0.01,badcfg=zero_rows")
    assert p["ber"] == 1e-6 and p["drop"] == 0.1 and p["prior_jump"] == 5.0 and p["badcfg"] == "zero_rows"
    assert flt.parse("badcfg=all")["badcfg"].split("+") == list(flt.BADCFG)
    for bad in ("drop=2", "ber=-1", "nosuch=1", "drop", "badcfg=huge", "dead_mode=x", "nan=nan"):
        with pytest.raises(ValueError):
            flt.parse(bad)
    with pytest.raises(ValueError):
        flt.FaultyFlight(InprocFlight(), "drop=0.1", None)


# ------------------------------------------------------------------ link faults
def test_ber_serial(lunar_small):
    m, f = _run(lunar_small, "ber=5e-6,seed=1")
    inj = f["injected"]
    assert inj["ber_packets"] >= 2
    # every corrupted packet is rejected (CRC, or framing / length when a COBS code byte or a delimiter
    # was hit), never taken as a frame: those frames are lost, the others served
    rej = _rej(f)
    assert rej["rej_crc"] + rej["rej_framing"] + rej["rej_length"] >= inj["ber_packets"]
    assert f["frames_served"] == f["frames_sent"] - inj["ber_packets"]
    assert f["frame_status"] == {"HDA_OK": f["frames_served"]}
    assert _served_after_fault(f, lunar_small.n_frames)


def test_drop(lunar_small):
    m, f = _run(lunar_small, "drop=0.25,seed=2")
    d = f["injected"]["drop"]
    assert d >= 1
    # a lost packet is a gap in the TC sequence count; its frame is simply missing
    assert f["counter_deltas"]["seq_gaps"] == d
    assert f["frames_served"] == f["frames_sent"] - d
    assert sum(_rej(f).values()) == 0
    assert _served_after_fault(f, lunar_small.n_frames)


def test_drop_row_chunk(lunar_small):
    """Frames split in 3 row chunks: a missing chunk abandons the partial frame (HDA_ERR_SEQUENCE for the
    out-of-order chunk, HDA_ERR_ABORTED for a partial frame dropped by the next frame's first chunk)."""
    m, f = _run(lunar_small, "drop=0.15,split=3,seed=1")
    assert f["injected"]["drop"] >= 1
    assert f["counter_deltas"]["rej_sequence"] >= 1
    assert (f["rejects"].get("HDA_ERR_SEQUENCE", 0) + f["rejects"].get("HDA_ERR_ABORTED", 0)
            == f["counter_deltas"]["rej_sequence"])
    assert 0 < f["frames_served"] < f["frames_sent"]
    assert f["frame_status"] == {"HDA_OK": f["frames_served"]}  # never a frame assembled from wrong rows


def test_duplicate(lunar_small):
    m, f = _run(lunar_small, "dup=0.3,seed=1")
    d = f["injected"]["dup"]
    assert d >= 1
    # the second copy is refused by the library (frame number not increasing) and counted as a command error
    assert f["frame_status"]["HDA_ERR_FRAME_ORDER"] == d
    assert f["counter_deltas"]["cmd_err"] == d
    assert f["frames_served"] == f["frames_sent"]


def test_reorder(lunar_small):
    m, f = _run(lunar_small, "reorder=0.3,seed=1")
    r = f["injected"]["reorder"]
    assert r >= 1
    # a frame arriving after its successor is refused (HDA_ERR_FRAME_ORDER), the successor is served
    assert f["late_frame_status"]["HDA_ERR_FRAME_ORDER"] == r
    assert f["frames_served"] == f["frames_sent"] - r


@pytest.mark.parametrize("link", ["serial", "can"])
def test_truncate(lunar_small, link):
    m, f = _run(lunar_small, "truncate=0.3,seed=2", link)
    t = f["injected"]["truncate"]
    assert t >= 1
    assert f["counter_deltas"]["rej_length"] == t and f["rejects"] == {"HDA_ERR_LENGTH": t}
    assert f["frames_served"] == f["frames_sent"] - t
    assert _served_after_fault(f, lunar_small.n_frames)


# ------------------------------------------------------------------ sensor / navigation faults
def test_lost_frames(lunar_small):
    m, f = _run(lunar_small, "lose=0.3,seed=1")
    lost = f["injected"]["lose"]
    assert 1 <= lost < lunar_small.n_frames
    assert f["frames_sent"] == lunar_small.n_frames - lost == f["frames_served"]
    assert sum(_rej(f).values()) == 0 and f["counter_deltas"]["seq_gaps"] == 0  # nothing on the link


# registration off for the pixel-count checks: on the small scenario (frames far apart) most frames do not
# register and are left out of the map, which would hide the pixel counts
NOREG = {"reg": {"enable": 0}}


@pytest.fixture(scope="module")
def base_pixels(lunar_small):
    return _run(lunar_small, "seed=1", "inproc", config_overrides=NOREG)[1]["pixels"]


@pytest.mark.parametrize("mode", ["flag", "noflag", "stuck"])
def test_dead_pixels(lunar_small, base_pixels, mode):
    m, f = _run(lunar_small, "dead=0.15,dead_mode=%s,seed=1" % mode, config_overrides=NOREG)
    n = f["injected"]["dead_px"]
    nf = lunar_small.n_frames
    npx = int(lunar_small.sensor["rows"]) * int(lunar_small.sensor["cols"])
    assert abs(n - 0.15 * npx) <= 1
    assert f["frame_status"] == {"HDA_OK": nf}  # absorbed
    px, px0 = f["pixels"], base_pixels
    assert px["px_used"] < px0["px_used"]
    if mode == "flag":      # skipped as flagged
        assert px["px_flagged"] - px0["px_flagged"] >= 0.9 * n * nf
    elif mode == "noflag":  # range 0: no return
        assert px["px_no_return"] - px0["px_no_return"] >= 0.9 * n * nf
    else:                   # frozen readings: off the DEM / outliers
        assert px["px_off_dem"] + px["px_outlier"] > px0["px_off_dem"] + px0["px_outlier"]


def test_outlier_burst(lunar_small, base_pixels):
    m, f = _run(lunar_small, "outlier_burst=0.1,burst_p=1,seed=1", config_overrides=NOREG)
    assert f["injected"]["outlier_burst_frames"] == lunar_small.n_frames and f["injected"]["outlier_px"] > 0
    assert f["frame_status"] == {"HDA_OK": lunar_small.n_frames}  # absorbed
    assert f["pixels"]["px_outlier"] > base_pixels["px_outlier"] + 100


def test_prior_jump(lunar_small):
    m, f = _run(lunar_small, "prior_jump=3.0,prior_jump_deg=0.05,jump_p=0.4,seed=1")
    assert f["injected"]["prior_jump_frames"] >= 1
    assert f["frame_status"] == {"HDA_OK": lunar_small.n_frames}  # absorbed (registered, or reported unused)


@pytest.mark.parametrize("field,code", [("prior", "HDA_ERR_POSE"), ("time", "HDA_ERR_NOT_FINITE"),
                                        ("ranges", "HDA_OK")])
@pytest.mark.parametrize("link", ["serial", "inproc"])
def test_nan_fields(lunar_small, field, code, link):
    m, f = _run(lunar_small, "nan=0.4,nan_field=%s,seed=1" % field, link)
    k = f["injected"]["nan_" + field]
    assert k >= 1
    n_ok = lunar_small.n_frames - (k if code != "HDA_OK" else 0)
    assert f["frame_status"].get(code, 0) >= k and f["frame_status"].get("HDA_OK", 0) == n_ok
    if link == "serial":
        assert f["counter_deltas"]["cmd_err"] == (k if code != "HDA_OK" else 0)
        assert sum(_rej(f).values()) == 0
    if field == "ranges":
        assert f["pixels"]["px_no_return"] > 0


def test_nan_scale_rejected(lunar_small):
    """A non-finite range scale in the FRAME header is a malformed message: rejected with HDA_ERR_MSG,
    counted, and the next frames are served."""
    m, f = _run(lunar_small, "nan=0.4,nan_field=scale,seed=1")
    k = f["injected"]["nan_scale"]
    assert k >= 1
    assert f["counter_deltas"]["rej_msg"] + f["frame_status"].get("HDA_ERR_NOT_FINITE", 0) == k
    assert f["frames_served"] == lunar_small.n_frames - k


# ------------------------------------------------------------------ configuration faults
EXPECTED_CFG = {"zero_rows": "HDA_ERR_FPA_SIZE", "zero_cols": "HDA_ERR_FPA_SIZE", "oversize_fpa": "HDA_ERR_FPA_SIZE",
                "oversize_dem": "HDA_ERR_GRID_SIZE", "zero_dem": "HDA_ERR_GRID_SIZE", "cell0": "HDA_ERR_CELL_SIZE",
                "cellneg": "HDA_ERR_CELL_SIZE", "cellnan": "HDA_ERR_CELL_SIZE"}


@pytest.mark.parametrize("link", ["serial", "inproc"])
def test_bad_configurations(lunar_small, link):
    m, f = _run(lunar_small, "badcfg=all", link)
    assert f["config_status"] == EXPECTED_CFG
    assert f["haa_status"] == {"footprint": "HDA_ERR_HAA_RADIUS"}
    # then the good configuration and parameters are taken: the whole run is served
    assert f["frame_status"] == {"HDA_OK": lunar_small.n_frames}
    if link == "serial":
        assert f["counter_deltas"]["cmd_err"] == len(EXPECTED_CFG) + 1
        assert f["last_error"] == "HDA_ERR_HAA_RADIUS"


def test_can_mixed(lunar_small):
    m, f = _run(lunar_small, "dup=0.2,reorder=0.2,lose=0.1,nan=0.1,seed=4", "can")
    inj = f["injected"]
    assert inj["dup"] + inj["reorder"] >= 1
    assert f["frame_status"].get("HDA_ERR_FRAME_ORDER", 0) + f["late_frame_status"].get("HDA_ERR_FRAME_ORDER", 0) \
        == inj["dup"] + inj["reorder"]


# ------------------------------------------------------------------ headline
def test_default_scenario_loss_and_dead_pixels(lunar_default):
    """10 % of the frames lost and 5 % of the FPA dead (clusters): still >= 98 % of the hazard nodes and a
    truly safe top site."""
    m, f = _run(lunar_default, "lose=0.1,dead=0.05,seed=1", "inproc")
    assert 0.05 <= f["injected"]["lose"] / lunar_default.n_frames <= 0.15
    assert f["injected"]["dead_px"] == round(0.05 * 128 * 128)
    assert m["hazards_detected_pct"] >= 98.0
    assert m["top_site_truly_safe"]
