"""The flight software as the harness drives it (above sil.sim): the one loader of libhda.so and its
ctypes binding, the links (sil.flight.link), the configuration builder, the quantisation, and the
adapters of the one flight interface (interface.py: in process, serial, CAN, PIL, fault injection).
Imports sil.sim only; never the scoring (scripts/check_sil_imports.py)."""
