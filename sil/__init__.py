"""hda software-in-the-loop harness. Layers, each importing only those below it:

    commands  run, campaign, compare, demo, record, plots, runplots, report (python -m sil ...)
    sil.score (truth in the map frame, metrics, demeval, bound)   sil.flight (binding, links, adapters)
    sil.sim   (terrain, trajectory, lidar, scenario, geometry, grid, hazards)

sil.score and sil.flight do not import each other; scripts/check_sil_imports.py (make check) enforces it."""
