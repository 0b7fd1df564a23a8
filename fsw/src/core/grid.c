/* DEM grid geometry and bilinear sampling with validity. */
#include <math.h>
#include <stddef.h>

#include "hda/hda_grid.h"
#include "hda/hda_limits.h"
#include "hda/hda_status.h"

int hda_grid_init(hda_grid_t *g, double x0, double y0, double cell, uint32_t rows, uint32_t cols)
{
    if (g == NULL) {
        return HDA_ERR_NULL;
    }
    if (rows < 8u || cols < 8u || rows > (uint32_t)HDA_DEM_MAX_ROWS || cols > (uint32_t)HDA_DEM_MAX_COLS) {
        return HDA_ERR_GRID_SIZE;
    }
    if (!isfinite(cell) || !(cell > 0.0) || cell > 1.0e4) {
        return HDA_ERR_CELL_SIZE;
    }
    if (!isfinite(x0) || !isfinite(y0) || fabs(x0) > 1.0e7 || fabs(y0) > 1.0e7) {
        return HDA_ERR_GRID_ORIGIN;
    }
    g->x0 = x0;
    g->y0 = y0;
    g->cell = cell;
    g->rows = rows;
    g->cols = cols;
    return HDA_OK;
}

void hda_grid_centre(const hda_grid_t *g, uint32_t i, uint32_t j, double *x, double *y)
{
    *x = g->x0 + ((double)j + 0.5) * g->cell;
    *y = g->y0 + ((double)i + 0.5) * g->cell;
}

void hda_grid_to_uv(const hda_grid_t *g, double x, double y, double *u, double *v)
{
    *u = (x - g->x0) / g->cell - 0.5;
    *v = (y - g->y0) / g->cell - 0.5;
}

int hda_grid_cell_of(const hda_grid_t *g, double x, double y, uint32_t *i, uint32_t *j)
{
    double cu = (x - g->x0) / g->cell;
    double cv = (y - g->y0) / g->cell;
    if (!(cu >= 0.0) || !(cv >= 0.0) || cu >= (double)g->cols || cv >= (double)g->rows) {
        return 0; /* also rejects NaN */
    }
    *j = (uint32_t)cu;
    *i = (uint32_t)cv;
    return 1;
}

int hda_grid_sample(const hda_grid_t *g, const float *z, double x, double y, double *out, double grad[2])
{
    double u, v, fu, fv, z00, z01, z10, z11;
    uint32_t i0, j0;
    size_t k;
    if (g == NULL || z == NULL || out == NULL) {
        return HDA_ERR_NULL;
    }
    hda_grid_to_uv(g, x, y, &u, &v);
    if (!(u >= 0.0) || !(v >= 0.0) || u > (double)(g->cols - 1u) || v > (double)(g->rows - 1u)) {
        return HDA_ERR_NO_DATA;
    }
    j0 = (uint32_t)u;
    i0 = (uint32_t)v;
    if (j0 >= g->cols - 1u) {
        j0 = g->cols - 2u;
    }
    if (i0 >= g->rows - 1u) {
        i0 = g->rows - 2u;
    }
    fu = u - (double)j0;
    fv = v - (double)i0;
    k = (size_t)i0 * g->cols + j0;
    z00 = (double)z[k];
    z01 = (double)z[k + 1u];
    z10 = (double)z[k + g->cols];
    z11 = (double)z[k + g->cols + 1u];
    if (!isfinite(z00) || !isfinite(z01) || !isfinite(z10) || !isfinite(z11)) {
        return HDA_ERR_NO_DATA;
    }
    *out = (1.0 - fv) * ((1.0 - fu) * z00 + fu * z01) + fv * ((1.0 - fu) * z10 + fu * z11);
    if (grad != NULL) {
        grad[0] = ((1.0 - fv) * (z01 - z00) + fv * (z11 - z10)) / g->cell;
        grad[1] = ((1.0 - fu) * (z10 - z00) + fu * (z11 - z01)) / g->cell;
    }
    return HDA_OK;
}
