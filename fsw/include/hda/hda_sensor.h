/**
 * @file hda_sensor.h
 * @brief Flash lidar sensor model: pinhole FPA with precomputed ray tables.
 *
 * Pixel (u, v), u the column and v the row, has its centre at integer (u, v)
 * and the unit direction d = normalize(((u - cx)/f, (v - cy)/f, 1)) in the
 * sensor frame S (+z boresight, +x along columns, +y along rows). Its corners
 * are at u +- 1/2, v +- 1/2. A range r gives the point p_S = r d.
 */
#ifndef HDA_SENSOR_H
#define HDA_SENSOR_H

#include <stdint.h>
#include "hda/hda_limits.h"
#include "hda/hda_geom.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hda_sensor_cfg {
    uint32_t cols;        /**< FPA columns, 2..HDA_FPA_MAX_COLS */
    uint32_t rows;        /**< FPA rows, 2..HDA_FPA_MAX_ROWS */
    double f;             /**< focal length, pixels, > 0 */
    double cx;            /**< principal point column, pixels, in [0, cols-1] */
    double cy;            /**< principal point row, pixels, in [0, rows-1] */
    double range_min;     /**< shortest valid range, m, >= 0 */
    double range_max;     /**< longest valid range, m, > range_min */
    double beam_sigma_px; /**< 1-sigma of the Gaussian beam profile across a pixel, pixels, > 0 */
} hda_sensor_cfg_t;

typedef struct hda_sensor {
    hda_sensor_cfg_t cfg;
    /** Unit ray of each pixel centre, index v*cols + u, x/y/z. */
    float ray[HDA_FPA_MAX_PIXELS][3];
    /** Unit ray of each pixel corner (u - 1/2 + a, v - 1/2 + b), index b*(cols+1) + a. */
    float corner[(HDA_FPA_MAX_ROWS + 1) * (HDA_FPA_MAX_COLS + 1)][3];
} hda_sensor_t;

/** Validate a sensor configuration: HDA_OK or HDA_ERR_FPA_SIZE, HDA_ERR_FOCAL,
 *  HDA_ERR_PRINCIPAL, HDA_ERR_RANGE_LIMITS, HDA_ERR_BEAM, HDA_ERR_NULL. */
int hda_sensor_check(const hda_sensor_cfg_t *cfg);

/** Validate cfg and precompute the ray tables. */
int hda_sensor_init(hda_sensor_t *s, const hda_sensor_cfg_t *cfg);

/** Unit ray of a (fractional) pixel position, computed (not from the table). */
hda_vec3_t hda_sensor_dir(const hda_sensor_cfg_t *cfg, double u, double v);

/** Unit ray of pixel centre (u, v) from the table. */
hda_vec3_t hda_sensor_ray(const hda_sensor_t *s, uint32_t u, uint32_t v);

/** Unit ray of corner (a, b), a in [0, cols], b in [0, rows], from the table. */
hda_vec3_t hda_sensor_corner(const hda_sensor_t *s, uint32_t a, uint32_t b);

/** Point in S of pixel (u, v) at range r: r * ray. */
hda_vec3_t hda_sensor_point(const hda_sensor_t *s, uint32_t u, uint32_t v, double r);

/** 1 when r is a usable range of this sensor: > 0 and within [range_min, range_max], so finite for a
 *  configuration that hda_sensor_check accepts (NaN fails every comparison, range_max is finite).
 *  The one range test of back-projection and registration; inline, as both call it per pixel. */
static inline int hda_sensor_range_ok(const hda_sensor_cfg_t *cfg, double r)
{
    return r > 0.0 && r >= cfg->range_min && r <= cfg->range_max;
}

/** Pixel coordinates (u, v) of a point p_S with p_S.z > 0. Returns 0 when p_S.z <= 0. */
int hda_sensor_project(const hda_sensor_cfg_t *cfg, hda_vec3_t p, double *u, double *v);

#ifdef __cplusplus
}
#endif

#endif /* HDA_SENSOR_H */
