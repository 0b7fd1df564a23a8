"""hda software-in-the-loop simulator: scenarios, sensor model, truth and metrics."""
