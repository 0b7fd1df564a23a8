"""Scoring (above sil.sim): truth in the map frame, the metrics of a run, DEM quality, the resolution
bound. Imports sil.sim only; never the flight software (scripts/check_sil_imports.py)."""
