/* hda_run_haa with arbitrary parameters after hda_load_dem of a small DEM.
 *   [rows] [cols] [cell sel] [dem kind] [hits kind] [params...] [dem bytes...] */
#include "fuzz_hda.h"

static hda_ctx_t ctx;
static float dem[HDA_DEM_MAX_CELLS];
static uint16_t hits[HDA_DEM_MAX_CELLS];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hda_config_t c = fz_small_config();
    hda_haa_params_t p;
    hda_haa_result_t r;
    fz_t z;
    uint32_t rows, cols, k, nc;
    uint8_t dk, hk;
    int rc;
    fz_init(&z, data, size);
    rows = 1u + fz_u8(&z) % 40u;
    cols = 1u + fz_u8(&z) % 40u;
    c.grid.rows = rows;
    c.grid.cols = cols;
    c.grid.cell = fz_f64(&z, 0.1);
    dk = fz_u8(&z);
    hk = fz_u8(&z);
    ctx.magic = 0u;
    if (hda_init(&ctx, &c) != HDA_OK) {
        return 0;
    }
    hda_haa_params_default(&p);
    p.radius_m = fz_f64(&z, 0.3);
    p.h_tol_m = fz_f64(&z, 0.3);
    p.slope_tol_rad = fz_f64(&z, 0.17);
    p.c_req = fz_u32v(&z, 1u, 65535u);
    p.step = fz_u32v(&z, 1u, rows);
    p.margin_m = fz_f64(&z, 0.1);
    p.vehicle_pos.x = fz_f64(&z, 0.2);
    p.vehicle_pos.y = fz_f64(&z, -0.2);
    p.vehicle_pos.z = fz_f64(&z, FZ_H);
    p.vehicle_att = fz_nadir(0, 0, 0).q;
    if (fz_u8(&z) >= 128u) {
        p.vehicle_att.w = fz_f64(&z, 0.1);
        p.vehicle_att.x = fz_f64(&z, 1.0);
        p.vehicle_att.y = fz_f64(&z, 0.1);
        p.vehicle_att.z = fz_f64(&z, 0.0);
    }
    p.divert_max_m = fz_f64(&z, 2.0);
    p.w_rough = fz_f64(&z, 1.0);
    p.w_slope = fz_f64(&z, 1.0);
    p.w_margin = fz_f64(&z, 1.0);
    p.w_divert = fz_f64(&z, 1.0);
    p.n_sites = fz_u32v(&z, 4u, HDA_MAX_SITES);
    p.clear_m = fz_f64(&z, 0.3);
    nc = rows * cols;
    for (k = 0; k < nc; k++) {
        uint8_t b = fz_u8(&z);
        uint32_t i = k / cols, j = k % cols;
        float v;
        switch (dk & 3u) {
        case 0: v = 0.01f * (float)j + 0.02f * (float)i + ((b > 240u) ? 0.5f : 0.0f); break; /* plane + rocks */
        case 1: v = 0.01f * (float)(int8_t)b; break;                                        /* noise */
        case 2: v = (b == 0xFFu) ? NAN : (b == 0xFEu) ? INFINITY : 0.1f * (float)(int8_t)b; break;
        default: v = (float)(int8_t)b * 1e3f; break;
        }
        if ((dk & 4u) && (i == rows / 2u)) {
            v = NAN; /* a no-data row */
        }
        dem[k] = v;
        hits[k] = (hk & 1u) ? (uint16_t)(b % 4u) : (uint16_t)(1u + (b & 1u));
    }
    rc = hda_load_dem(&ctx, dem, (hk & 2u) ? NULL : hits, rows, cols);
    FZ_CHECK(rc == HDA_OK || rc == HDA_ERR_DEM_EMPTY || rc == HDA_ERR_RANGE);
    if (rc != HDA_OK) {
        return 0;
    }
    memset(&r, 0, sizeof r);
    rc = hda_run_haa(&ctx, &p, &r);
    FZ_CHECK(rc <= 0);
    if (rc == HDA_OK) {
        const uint8_t *cm = hda_class_map(&ctx), *sm = hda_safe_map(&ctx);
        FZ_CHECK(r.n_sites <= p.n_sites && r.n_sites <= HDA_MAX_SITES);
        FZ_CHECK(r.n_candidates <= r.n_safe && r.n_safe <= r.n_evaluated && r.n_evaluated <= nc);
        for (k = 0; k < r.n_sites; k++) {
            FZ_CHECK(r.sites[k].row < rows && r.sites[k].col < cols);
            FZ_CHECK(sm[r.sites[k].row * cols + r.sites[k].col] == HDA_SAFE_YES);
            FZ_CHECK(k == 0u || r.sites[k].score >= r.sites[k - 1u].score);
            /* the clearance asked: no unsafe centre at d^2 s^2 < clear_m^2 - 1e-9 */
            FZ_CHECK(r.sites[k].clearance_m * r.sites[k].clearance_m >= p.clear_m * p.clear_m - 2e-9);
            FZ_CHECK(r.sites[k].clearance_m <= p.clear_m + p.radius_m + 1e-9);
        }
        for (k = 0; k < nc; k++) {
            FZ_CHECK(cm[k] <= 0x1Fu);
            FZ_CHECK(sm[k] == HDA_SAFE_NO || sm[k] == HDA_SAFE_YES || sm[k] == HDA_SAFE_NA);
        }
        /* the same call again gives bit-identical results (determinism) */
        {
            hda_haa_result_t r2;
            memset(&r2, 0, sizeof r2);
            FZ_CHECK(hda_run_haa(&ctx, &p, &r2) == HDA_OK && memcmp(&r, &r2, sizeof r) == 0);
        }
    }
    return 0;
}
