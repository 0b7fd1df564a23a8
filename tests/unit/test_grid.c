/* Unit tests of fsw/src/core/grid.c: geometry, bilinear sampling, no-data borders. */
#include "hda_test.h"
#include "hda/hda_grid.h"
#include "hda/hda_limits.h"
#include "hda/hda_status.h"

#define R 16
#define C 20
static float z[R * C];

static void plane(hda_grid_t *g, double a, double b, double d)
{
    uint32_t i, j;
    for (i = 0; i < g->rows; i++) {
        for (j = 0; j < g->cols; j++) {
            double x, y;
            hda_grid_centre(g, i, j, &x, &y);
            z[i * g->cols + j] = (float)(a * x + b * y + d);
        }
    }
}

static void test_init_rejects(void **state)
{
    hda_grid_t g;
    (void)state;
    assert_int_equal(hda_grid_init(NULL, 0, 0, 1, R, C), HDA_ERR_NULL);
    assert_int_equal(hda_grid_init(&g, 0, 0, 1, 0, C), HDA_ERR_GRID_SIZE);
    assert_int_equal(hda_grid_init(&g, 0, 0, 1, R, 0), HDA_ERR_GRID_SIZE);
    assert_int_equal(hda_grid_init(&g, 0, 0, 1, HDA_DEM_MAX_ROWS + 1, C), HDA_ERR_GRID_SIZE);
    assert_int_equal(hda_grid_init(&g, 0, 0, 1, R, HDA_DEM_MAX_COLS + 1), HDA_ERR_GRID_SIZE);
    assert_int_equal(hda_grid_init(&g, 0, 0, 0.0, R, C), HDA_ERR_CELL_SIZE);
    assert_int_equal(hda_grid_init(&g, 0, 0, -0.1, R, C), HDA_ERR_CELL_SIZE);
    assert_int_equal(hda_grid_init(&g, 0, 0, NAN, R, C), HDA_ERR_CELL_SIZE);
    assert_int_equal(hda_grid_init(&g, INFINITY, 0, 0.1, R, C), HDA_ERR_GRID_ORIGIN);
    assert_int_equal(hda_grid_init(&g, 0, NAN, 0.1, R, C), HDA_ERR_GRID_ORIGIN);
    assert_int_equal(hda_grid_init(&g, -1, -2, 0.1, R, C), HDA_OK);
}

static void test_cell_round_trip(void **state)
{
    hda_grid_t g;
    uint32_t i, j, ii, jj;
    (void)state;
    assert_int_equal(hda_grid_init(&g, -1.0, -2.0, 0.25, R, C), HDA_OK);
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            double x, y, u, v;
            hda_grid_centre(&g, i, j, &x, &y);
            assert_near(x, -1.0 + (j + 0.5) * 0.25, 1e-12);
            assert_near(y, -2.0 + (i + 0.5) * 0.25, 1e-12);
            assert_int_equal(hda_grid_cell_of(&g, x, y, &ii, &jj), 1);
            assert_int_equal(ii, i);
            assert_int_equal(jj, j);
            hda_grid_to_uv(&g, x, y, &u, &v);
            assert_near(u, j, 1e-12);
            assert_near(v, i, 1e-12);
        }
    }
    assert_int_equal(hda_grid_cell_of(&g, -1.0001, 0, &ii, &jj), 0);
    assert_int_equal(hda_grid_cell_of(&g, 0, -2.0 + R * 0.25 - 1e-9, &ii, &jj), 1);
    assert_int_equal(ii, R - 1);
    assert_int_equal(hda_grid_cell_of(&g, 0, -2.0 + R * 0.25, &ii, &jj), 0);
    assert_int_equal(hda_grid_cell_of(&g, -1.0 + C * 0.25, 0, &ii, &jj), 0);
    assert_int_equal(hda_grid_cell_of(&g, NAN, 0, &ii, &jj), 0);
}

static void test_bilinear_plane_exact(void **state)
{
    hda_grid_t g;
    double x, y, out, grad[2];
    int k;
    (void)state;
    assert_int_equal(hda_grid_init(&g, 0.0, 0.0, 0.5, R, C), HDA_OK);
    plane(&g, 0.125, -0.25, 3.0); /* exactly representable in float */
    for (k = 0; k < 50; k++) {
        x = 0.25 + (C - 1) * 0.5 * (k % 10) / 10.0 + 0.0123 * k;
        y = 0.25 + (R - 1) * 0.5 * (k / 10) / 5.0 + 0.0071 * k;
        if (x > 0.25 + (C - 1) * 0.5 || y > 0.25 + (R - 1) * 0.5) {
            continue;
        }
        assert_int_equal(hda_grid_sample(&g, z, x, y, &out, grad), HDA_OK);
        assert_near(out, 0.125 * x - 0.25 * y + 3.0, 1e-6);
        assert_near(grad[0], 0.125, 1e-6);
        assert_near(grad[1], -0.25, 1e-6);
    }
    /* at a cell centre the sample is the cell value */
    hda_grid_centre(&g, 3, 4, &x, &y);
    assert_int_equal(hda_grid_sample(&g, z, x, y, &out, NULL), HDA_OK);
    assert_near(out, z[3 * C + 4], 1e-7);
}

static void test_bilinear_no_data(void **state)
{
    hda_grid_t g;
    double x, y, out;
    (void)state;
    assert_int_equal(hda_grid_init(&g, 0.0, 0.0, 1.0, R, C), HDA_OK);
    plane(&g, 0, 0, 1.0);
    z[5 * C + 5] = NAN;
    /* any point whose four surrounding centres include (5,5) has no data */
    hda_grid_centre(&g, 5, 5, &x, &y);
    assert_int_equal(hda_grid_sample(&g, z, x - 0.4, y - 0.4, &out, NULL), HDA_ERR_NO_DATA);
    assert_int_equal(hda_grid_sample(&g, z, x + 0.4, y + 0.4, &out, NULL), HDA_ERR_NO_DATA);
    assert_int_equal(hda_grid_sample(&g, z, x + 0.4, y - 0.4, &out, NULL), HDA_ERR_NO_DATA);
    /* one cell further away is fine */
    assert_int_equal(hda_grid_sample(&g, z, x + 1.2, y, &out, NULL), HDA_OK);
    assert_near(out, 1.0, 0);
    /* outside the centre lattice (the outer half cell) is no data, not extrapolated */
    assert_int_equal(hda_grid_sample(&g, z, 0.4, 3.0, &out, NULL), HDA_ERR_NO_DATA);
    assert_int_equal(hda_grid_sample(&g, z, 3.0, R - 0.4, &out, NULL), HDA_ERR_NO_DATA);
    assert_int_equal(hda_grid_sample(&g, z, NAN, 3.0, &out, NULL), HDA_ERR_NO_DATA);
    /* the last centre is still inside */
    assert_int_equal(hda_grid_sample(&g, z, C - 0.5, R - 0.5, &out, NULL), HDA_OK);
    assert_int_equal(hda_grid_sample(NULL, z, 1, 1, &out, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_grid_sample(&g, NULL, 1, 1, &out, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_grid_sample(&g, z, 1, 1, NULL, NULL), HDA_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_rejects),
        cmocka_unit_test(test_cell_round_trip),
        cmocka_unit_test(test_bilinear_plane_exact),
        cmocka_unit_test(test_bilinear_no_data),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
