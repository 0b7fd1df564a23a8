"""The DEM grid (docs/architecture.md section 3): the flight grid of a scenario, of the truth maps and
of the flight maps."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Grid:
    """DEM grid: (x0, y0) the south-west corner, cell (i, j) centred at
    x0 + (j + 0.5) cell, y0 + (i + 0.5) cell, arrays indexed [row, col]."""
    x0: float
    y0: float
    cell: float
    rows: int
    cols: int

    @staticmethod
    def centred(rows, cols, cell, cx=0.0, cy=0.0):
        return Grid(round(cx - 0.5 * cols * cell, 12), round(cy - 0.5 * rows * cell, 12), cell, rows, cols)

    def xc(self):
        return self.x0 + (np.arange(self.cols) + 0.5) * self.cell

    def yc(self):
        return self.y0 + (np.arange(self.rows) + 0.5) * self.cell

    def ij(self, x, y):
        """Row, column of the cell containing (x, y) (may be out of range)."""
        j = np.floor((np.asarray(x, float) - self.x0) / self.cell).astype(np.int64)
        i = np.floor((np.asarray(y, float) - self.y0) / self.cell).astype(np.int64)
        return i, j

    def as_dict(self):
        return {"x0": self.x0, "y0": self.y0, "cell": self.cell, "rows": self.rows, "cols": self.cols}

