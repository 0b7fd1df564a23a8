/* Flash lidar pinhole model and its precomputed ray tables. */
#include <math.h>
#include <stddef.h>

#include "hda/hda_sensor.h"
#include "hda/hda_status.h"

int hda_sensor_check(const hda_sensor_cfg_t *cfg)
{
    if (cfg == NULL) {
        return HDA_ERR_NULL;
    }
    if (cfg->cols < 2u || cfg->rows < 2u || cfg->cols > (uint32_t)HDA_FPA_MAX_COLS ||
        cfg->rows > (uint32_t)HDA_FPA_MAX_ROWS) {
        return HDA_ERR_FPA_SIZE;
    }
    if (!isfinite(cfg->f) || !(cfg->f > 0.0) || cfg->f > 1.0e7) {
        return HDA_ERR_FOCAL;
    }
    if (!isfinite(cfg->cx) || !isfinite(cfg->cy) || cfg->cx < 0.0 || cfg->cy < 0.0 ||
        cfg->cx > (double)(cfg->cols - 1u) || cfg->cy > (double)(cfg->rows - 1u)) {
        return HDA_ERR_PRINCIPAL;
    }
    if (!isfinite(cfg->range_min) || !isfinite(cfg->range_max) || cfg->range_min < 0.0 ||
        !(cfg->range_max > cfg->range_min) || cfg->range_max > 1.0e6) {
        return HDA_ERR_RANGE_LIMITS;
    }
    if (!isfinite(cfg->beam_sigma_px) || !(cfg->beam_sigma_px > 0.0) || cfg->beam_sigma_px > 10.0) {
        return HDA_ERR_BEAM;
    }
    return HDA_OK;
}

hda_vec3_t hda_sensor_dir(const hda_sensor_cfg_t *cfg, double u, double v)
{
    return hda_v3_normalize(hda_v3((u - cfg->cx) / cfg->f, (v - cfg->cy) / cfg->f, 1.0));
}

static void store3(float dst[3], hda_vec3_t v)
{
    dst[0] = (float)v.x;
    dst[1] = (float)v.y;
    dst[2] = (float)v.z;
}

int hda_sensor_init(hda_sensor_t *s, const hda_sensor_cfg_t *cfg)
{
    uint32_t u, v;
    int st;
    if (s == NULL) {
        return HDA_ERR_NULL;
    }
    st = hda_sensor_check(cfg);
    if (st != HDA_OK) {
        return st;
    }
    s->cfg = *cfg;
    for (v = 0; v < cfg->rows; v++) {
        for (u = 0; u < cfg->cols; u++) {
            store3(s->ray[v * cfg->cols + u], hda_sensor_dir(cfg, (double)u, (double)v));
        }
    }
    for (v = 0; v <= cfg->rows; v++) {
        for (u = 0; u <= cfg->cols; u++) {
            store3(s->corner[v * (cfg->cols + 1u) + u], hda_sensor_dir(cfg, (double)u - 0.5, (double)v - 0.5));
        }
    }
    return HDA_OK;
}

hda_vec3_t hda_sensor_ray(const hda_sensor_t *s, uint32_t u, uint32_t v)
{
    const float *r = s->ray[v * s->cfg.cols + u];
    return hda_v3((double)r[0], (double)r[1], (double)r[2]);
}

hda_vec3_t hda_sensor_corner(const hda_sensor_t *s, uint32_t a, uint32_t b)
{
    const float *r = s->corner[b * (s->cfg.cols + 1u) + a];
    return hda_v3((double)r[0], (double)r[1], (double)r[2]);
}

hda_vec3_t hda_sensor_point(const hda_sensor_t *s, uint32_t u, uint32_t v, double r)
{
    return hda_v3_scale(hda_sensor_ray(s, u, v), r);
}

int hda_sensor_project(const hda_sensor_cfg_t *cfg, hda_vec3_t p, double *u, double *v)
{
    if (!(p.z > 0.0)) {
        return 0;
    }
    *u = cfg->cx + cfg->f * p.x / p.z;
    *v = cfg->cy + cfg->f * p.y / p.z;
    return 1;
}
