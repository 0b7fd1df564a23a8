"""The simulator (bottom layer): terrain, trajectory, lidar, scenario generation and file format, the
geometry helpers, the DEM grid and the hazard criteria that make a scenario's truth maps. It imports no
other part of the harness (scripts/check_sil_imports.py)."""
