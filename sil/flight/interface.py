"""The flight interface: what a run drives, whatever carries it (docs/architecture.md, the harness).

Every adapter implements `Flight`: in process (InprocFlight, sil/flight/inproc.py), over the serial or CAN
link (FswClient, sil/flight/link/client.py), through the bare-metal image under qemu (PilClient,
sil/flight/pil.py), and fault injection as a wrapper around any of them (FaultyFlight,
sil/flight/faults.py).

    configure(cfg)                                  cfg: {group: {field: value}} (sil/flight/config.py)
    push_frame(number, t, ranges_m, prior, flags)   -> pose dict (the POSE telemetry's fields, docs/icd.md);
                                                       its 'status' is hda_push_frame's, never an exception
    finish()                                        hda_finish_dem -> the map frame against its anchor (the
                                                       ANCHOR telemetry's fields, binding.reanchor_dict), or
                                                       None from an adapter that cannot tell
    run_haa(params)                                 params: the HAA fields (sil/flight/config.py haa_params)
                                                    -> {'sites': [site dicts], ...} (the SITES telemetry's
                                                       fields, the operating point among them)
    maps()                                          -> {name: array} for MAP_NAMES
    status(), alive(), close()

Ranges are metres. Each adapter quantises them inside the interface (sil/flight/quantise.py): the links
send 16-bit counts and the in-process adapter hands the library the floats the flight software decodes
from them, so all give the same maps bit for bit. fmt=RANGE_F32 sends floats as they are (fault
injection's non-finite ranges).

Two hooks let a wrapper add to a run without the run branching on it: settle(poses) after the last frame
(the poses of the frames that got none back), and extra_metrics() (the fault report, the PIL counts)."""
from __future__ import annotations

# the maps of a run, in download order (maps())
MAP_NAMES = ("dem", "dem_raw", "confidence", "class", "safe")


class Flight:
    """Base of the adapters: the hooks' defaults and the context manager."""

    link = "?"

    def settle(self, poses):
        """After the last frame: the poses array of the run, completed where the adapter knows better."""
        return poses

    def extra_metrics(self) -> dict:
        """Entries this adapter adds to a run's metrics."""
        return {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        pass
