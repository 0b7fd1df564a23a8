/*
 * Unit tests of the registration template (fsw/src/sr/register.c): the template refreshed in
 * slices over several frames equals the box mean computed directly (the full rebuild it
 * replaces), the front template stays in use until the back one is complete, and the pyramid
 * levels are the 2 x 2 means. register.c is included with a small per-frame budget so that a
 * refresh spans several calls on a small grid.
 */
#define HDA_REG_REFRESH_UNITS 2000u
#include "../../fsw/src/sr/register.c"

#include "hda_test.h"

#define ROWS 96u
#define COLS 120u
#define MIN_HITS 2u

static float w[ROWS * COLS], wz[ROWS * COLS];
static uint16_t hits[ROWS * COLS];
static hda_reg_t reg;
static hda_reg_work_t work;

/* Deterministic pseudo-random map: some cells empty, some below min_hits, a few empty holes. */
static void make_map(uint32_t seed)
{
    uint32_t x = seed * 2654435761u + 1u, k;
    for (k = 0u; k < ROWS * COLS; k++) {
        const uint32_t i = k / COLS, j = k % COLS;
        x = x * 1664525u + 1013904223u;
        hits[k] = (uint16_t)(((x >> 24) & 15u) == 0u ? (x >> 20) & 1u : 2u + (x >> 24) % 4u); /* 1 in 16 not live */
        w[k] = (hits[k] == 0u) ? 0.0f : 0.1f + (float)((x >> 8) & 0xffu) / 64.0f;
        wz[k] = w[k] * (float)(0.01 * (double)i - 0.02 * (double)j + 0.3 * sin(0.4 * (double)k) + (double)seed);
        if (i >= 40u && i < 52u && j >= 60u && j < 75u) { /* a hole: the box there lacks data */
            hits[k] = 0u;
            w[k] = 0.0f;
            wz[k] = 0.0f;
        }
    }
}

static hda_reg_env_t env_of(const hda_reg_cfg_t *cfg, const hda_sensor_t *s, const hda_grid_t *g)
{
    hda_reg_env_t e;
    e.cfg = cfg;
    e.sensor = s;
    e.map.grid = g;
    e.map.w = w;
    e.map.wz = wz;
    e.map.hits = hits;
    e.frames = 1u;
    e.last_time_s = 0.0;
    e.finest_only = 0u;
    return e;
}

/* The template node (I, J) computed directly: mean of the live cells' means over the box of
 * (2 half + 1) k DEM cells centred on block (I, J); no data under 3/4 of the box live. */
static double reference_node(uint32_t k, uint32_t half, uint32_t I, uint32_t J)
{
    const int side = (int)((2u * half + 1u) * k);
    const int i0 = (int)((I - (int)half) * k), j0 = (int)((J - (int)half) * k);
    double s = 0.0;
    int n = 0, i, j;
    for (i = i0; i < i0 + side; i++) {
        for (j = j0; j < j0 + side; j++) {
            size_t c;
            if (i < 0 || j < 0 || i >= (int)((ROWS / k) * k) || j >= (int)((COLS / k) * k)) {
                continue;
            }
            c = (size_t)i * COLS + (size_t)j;
            if (hits[c] >= MIN_HITS && w[c] > 0.0f) {
                s += (double)wz[c] / (double)w[c];
                n++;
            }
        }
    }
    return (4 * n >= 3 * side * side && n > 0) ? s / n : NAN;
}

static void check_front_equals_reference(void)
{
    const hda_reg_tmpl_geom_t *geo = &reg.geom[reg.front];
    const float *t = work.tmpl[reg.front];
    uint32_t I, J, nan_nodes = 0u, data_nodes = 0u, live = 0u, c;
    for (I = 0u; I < geo->rows[0]; I++) {
        for (J = 0u; J < geo->cols[0]; J++) {
            const double ref = reference_node(geo->block, geo->half, I, J);
            const float got = t[I * geo->cols[0] + J];
            if (isnan(ref)) {
                assert_true(isnan(got));
                nan_nodes++;
            } else {
                assert_near(got, ref, 2.0e-5);
                data_nodes++;
            }
        }
    }
    assert_true(nan_nodes > 0u && data_nodes > nan_nodes); /* edges and the hole, data elsewhere */
    for (c = 0u; c < (ROWS / geo->block) * geo->block * COLS; c++) {
        live += (c % COLS < (COLS / geo->block) * geo->block && hits[c] >= MIN_HITS && w[c] > 0.0f) ? 1u : 0u;
    }
    assert_int_equal(reg.live_cells, live);
}

static void setup_cfg(hda_reg_cfg_t *cfg, hda_grid_t *g, hda_sensor_t *s)
{
    hda_config_t c;
    hda_config_default(&c);
    *cfg = c.reg;
    cfg->min_hits = MIN_HITS;
    cfg->levels = 2u;
    memset(g, 0, sizeof *g);
    g->x0 = 0.0;
    g->y0 = 0.0;
    g->cell = 0.1;
    g->rows = ROWS;
    g->cols = COLS;
    memset(s, 0, sizeof *s);
    s->cfg.f = 100.0;
}

static void test_sliced_refresh_equals_direct_box(void **state)
{
    static hda_reg_cfg_t cfg;
    static hda_grid_t g;
    static hda_sensor_t s;
    hda_reg_env_t e;
    uint32_t calls;
    (void)state;
    setup_cfg(&cfg, &g, &s);
    e = env_of(&cfg, &s, &g);
    make_map(1u);
    hda_reg_clear(&reg);
    reg.footprint_m = 0.8; /* half a footprint = 4 cells: box of 9 cells, blocks of 3, half 1 */
    /* the first template: the whole cycle in the first call (after the anchor frame, so that the next
     * frame registers) */
    (void)hda_reg_refresh(&reg, &work, &e);
    assert_true(reg.ready);
    assert_int_equal(reg.geom[reg.front].block, 3u);
    assert_int_equal(reg.geom[reg.front].half, 1u);
    check_front_equals_reference();

    /* a new map: the front template stays as it was until the back one is complete */
    {
        static float before[HDA_REG_TMPL_TOTAL];
        const uint32_t front = reg.front;
        memcpy(before, work.tmpl[front], sizeof before);
        make_map(2u);
        for (calls = 0u; calls < 100u && reg.front == front; calls++) {
            assert_memory_equal(work.tmpl[front], before, sizeof before);
            (void)hda_reg_refresh(&reg, &work, &e);
        }
        assert_int_not_equal(reg.front, front);
        assert_true(calls > 2u); /* spread over frames: each call within the budget */
        check_front_equals_reference();
    }
}

static void test_pyramid_is_two_by_two_means(void **state)
{
    static hda_reg_cfg_t cfg;
    static hda_grid_t g;
    static hda_sensor_t s;
    hda_reg_env_t e;
    const hda_reg_tmpl_geom_t *geo;
    const float *t;
    uint32_t i, j, calls;
    (void)state;
    setup_cfg(&cfg, &g, &s);
    e = env_of(&cfg, &s, &g);
    make_map(3u);
    hda_reg_clear(&reg);
    reg.footprint_m = 0.8;
    for (calls = 0u; calls < 100u && !reg.ready; calls++) {
        (void)hda_reg_refresh(&reg, &work, &e);
    }
    assert_true(reg.ready);
    geo = &reg.geom[reg.front];
    t = work.tmpl[reg.front];
    assert_int_equal(geo->levels, 2u);
    for (i = 0u; i < geo->rows[1]; i++) {
        for (j = 0u; j < geo->cols[1]; j++) {
            double sum = 0.0;
            int n = 0, a, b;
            for (a = 0; a < 2; a++) {
                for (b = 0; b < 2; b++) {
                    const float v = t[(2u * i + (uint32_t)a) * geo->cols[0] + 2u * j + (uint32_t)b];
                    if (isfinite(v)) {
                        sum += (double)v;
                        n++;
                    }
                }
            }
            if (n >= 2) {
                assert_near(t[geo->off[1] + i * geo->cols[1] + j], sum / n, 1.0e-5);
            } else {
                assert_true(isnan(t[geo->off[1] + i * geo->cols[1] + j]));
            }
        }
    }
}

static void test_refresh_budget_bounds_each_call(void **state)
{
    static hda_reg_cfg_t cfg;
    static hda_grid_t g;
    static hda_sensor_t s;
    hda_reg_env_t e;
    uint32_t calls, units;
    (void)state;
    setup_cfg(&cfg, &g, &s);
    e = env_of(&cfg, &s, &g);
    make_map(4u);
    hda_reg_clear(&reg);
    reg.footprint_m = 0.8;
    (void)hda_reg_refresh(&reg, &work, &e);
    for (calls = 0u; calls < 200u; calls++) {
        const hda_reg_tmpl_geom_t *geo = &reg.geom[1u - reg.front];
        const uint32_t pyr_units = 4u * (geo->rows[1] * geo->cols[1]);
        const uint32_t box_row_units = geo->cols[0] * (2u * geo->half + 2u);
        const uint32_t block_row_units = geo->block * geo->block * geo->cols[0];
        uint32_t last = (pyr_units > box_row_units) ? pyr_units : box_row_units;
        last = (block_row_units > last) ? block_row_units : last;
        units = hda_reg_refresh(&reg, &work, &e);
        /* within the budget plus the last item started: a block row, a box row or the pyramid */
        assert_true(units > 0u);
        assert_true(units <= HDA_REG_REFRESH_UNITS + last);
    }
    cfg.enable = 0u; /* registration off: no refresh work at all */
    assert_int_equal(hda_reg_refresh(&reg, &work, &e), 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sliced_refresh_equals_direct_box),
        cmocka_unit_test(test_pyramid_is_two_by_two_means),
        cmocka_unit_test(test_refresh_budget_bounds_each_call),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
