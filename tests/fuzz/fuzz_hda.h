/* Small valid configuration, nadir poses and synthetic frames shared by the
 * library and application fuzz targets (all within FUZZ_CAPS). */
#ifndef HDA_FUZZ_HDA_H
#define HDA_FUZZ_HDA_H

#include <math.h>

#include "fuzz.h"
#include "hda/hda.h"

#define FZ_NC 16u  /* FPA columns */
#define FZ_NR 16u  /* FPA rows */
#define FZ_GRID 48u /* DEM rows = cols */
#define FZ_CELL 0.1
#define FZ_H 20.0  /* nominal height above z = 0, m */

#if FZ_NC > HDA_FPA_MAX_COLS || FZ_NR > HDA_FPA_MAX_ROWS || FZ_GRID > HDA_DEM_MAX_ROWS || FZ_GRID > HDA_DEM_MAX_COLS
#error "fuzz configuration larger than the capacities"
#endif

/* Nadir sensor 16 x 16, f = 64 px: at 20 m a pixel is 0.31 m, the FPA 5 m
 * wide over a DEM of 48 x 48 cells of 0.1 m (4.8 m). */
static inline hda_config_t fz_small_config(void)
{
    hda_config_t c;
    hda_config_default(&c);
    c.sensor.cols = FZ_NC;
    c.sensor.rows = FZ_NR;
    c.sensor.f = 64.0;
    c.sensor.cx = (FZ_NC - 1u) / 2.0;
    c.sensor.cy = (FZ_NR - 1u) / 2.0;
    c.sensor.range_min = 1.0;
    c.sensor.range_max = 100.0;
    c.sensor.beam_sigma_px = 0.4;
    c.grid.x0 = -0.5 * FZ_GRID * FZ_CELL;
    c.grid.y0 = -0.5 * FZ_GRID * FZ_CELL;
    c.grid.cell = FZ_CELL;
    c.grid.rows = FZ_GRID;
    c.grid.cols = FZ_GRID;
    c.reg.levels = 2u;
    c.reg.max_iter = 4u;
    c.sr.filter_iters = 2u;
    return c;
}

static inline hda_pose_t fz_nadir(double x, double y, double h)
{
    hda_pose_t p;
    p.q.w = 0.0; /* 180 degrees about x: sensor +z looks down */
    p.q.x = 1.0;
    p.q.y = 0.0;
    p.q.z = 0.0;
    p.t.x = x;
    p.t.y = y;
    p.t.z = h;
    return p;
}

/* Range of pixel (u, v) to the plane z = 0 from a nadir sensor at height h. */
static inline float fz_flat_range(uint32_t u, uint32_t v, double h)
{
    double dx = ((double)u - (FZ_NC - 1u) / 2.0) / 64.0, dy = ((double)v - (FZ_NR - 1u) / 2.0) / 64.0;
    return (float)(h * sqrt(1.0 + dx * dx + dy * dy));
}

/* A pose near nadir at FZ_H, perturbed by 7 input bytes (cm, mrad). */
static inline hda_pose_t fz_pose(fz_t *z)
{
    hda_pose_t p = fz_nadir(0.01 * (int8_t)fz_u8(z), 0.01 * (int8_t)fz_u8(z), FZ_H + 0.05 * (int8_t)fz_u8(z));
    double ax = 1e-3 * (int8_t)fz_u8(z), ay = 1e-3 * (int8_t)fz_u8(z), az = 1e-3 * (int8_t)fz_u8(z);
    /* small rotation composed on the right: q * (1, a/2) normalised */
    hda_quat_t d = { 1.0, 0.5 * ax, 0.5 * ay, 0.5 * az };
    hda_quat_t q = hda_q_normalize(hda_q_mul(p.q, d));
    uint8_t s = fz_u8(z);
    p.q = q;
    if (s >= 250u) { /* now and then a raw, probably invalid, pose */
        p.q.w = fz_f64(z, p.q.w);
        p.t.x = fz_f64(z, 1.0);
        p.t.z = fz_f64(z, FZ_H);
    }
    return p;
}

#endif
