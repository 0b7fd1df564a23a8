/**
 * @file hda_grid.h
 * @brief DEM grid geometry in the landing-site frame and bilinear sampling.
 *
 * The grid is regular in L: origin (x0, y0) is the south-west (minimum)
 * corner, square cells of size `cell`, `rows` x `cols` cells stored row-major
 * with row index i increasing northward (+y) and column index j increasing
 * eastward (+x). Cell (i, j) has its centre at
 *     x = x0 + (j + 0.5) cell,  y = y0 + (i + 0.5) cell.
 * Continuous grid coordinates (u, v) put cell centres on integers:
 *     u = (x - x0)/cell - 0.5 (column),  v = (y - y0)/cell - 0.5 (row).
 * A cell without data holds NaN in a float grid; sampling never interpolates
 * across a no-data cell.
 */
#ifndef HDA_GRID_H
#define HDA_GRID_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hda_grid {
    double x0;      /**< west edge of the grid, m */
    double y0;      /**< south edge of the grid, m */
    double cell;    /**< cell size, m, > 0 */
    uint32_t rows;  /**< number of rows (northward), 1..HDA_DEM_MAX_ROWS */
    uint32_t cols;  /**< number of columns (eastward), 1..HDA_DEM_MAX_COLS */
} hda_grid_t;

/** Validate and fill a grid. Returns HDA_OK, HDA_ERR_NULL, HDA_ERR_GRID_SIZE,
 *  HDA_ERR_CELL_SIZE or HDA_ERR_GRID_ORIGIN. */
int hda_grid_init(hda_grid_t *g, double x0, double y0, double cell, uint32_t rows, uint32_t cols);

/** Centre of cell (i, j) in L. */
void hda_grid_centre(const hda_grid_t *g, uint32_t i, uint32_t j, double *x, double *y);

/** Continuous grid coordinates of (x, y): u column, v row (cell centres on integers). */
void hda_grid_to_uv(const hda_grid_t *g, double x, double y, double *u, double *v);

/** Cell containing (x, y). Returns 1 and sets (i, j) when inside, else 0. */
int hda_grid_cell_of(const hda_grid_t *g, double x, double y, uint32_t *i, uint32_t *j);

/**
 * Bilinear sample of z at (x, y), with gradient dz/dx, dz/dy in m/m.
 * Returns HDA_OK, or HDA_ERR_NO_DATA when (x, y) is not surrounded by four
 * cell centres of the grid that all hold data (finite values); HDA_ERR_NULL.
 * grad may be NULL.
 */
int hda_grid_sample(const hda_grid_t *g, const float *z, double x, double y, double *out, double grad[2]);

#ifdef __cplusplus
}
#endif

#endif /* HDA_GRID_H */
