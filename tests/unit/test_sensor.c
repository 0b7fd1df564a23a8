/* Unit tests of fsw/src/core/sensor.c: pinhole rays, corners, projection, checks. */
#include "hda_test.h"
#include "hda/hda_sensor.h"
#include "hda/hda_status.h"

static hda_sensor_t s;

static hda_sensor_cfg_t cfg128(void)
{
    hda_sensor_cfg_t c;
    c.cols = 128;
    c.rows = 96;
    c.f = 900.0;
    c.cx = 63.5;
    c.cy = 47.5;
    c.range_min = 1.0;
    c.range_max = 2000.0;
    c.beam_sigma_px = 0.4;
    return c;
}

static void test_check_rejects(void **state)
{
    hda_sensor_cfg_t c = cfg128();
    (void)state;
    assert_int_equal(hda_sensor_check(&c), HDA_OK);
    assert_int_equal(hda_sensor_check(NULL), HDA_ERR_NULL);
    c.cols = 0; assert_int_equal(hda_sensor_check(&c), HDA_ERR_FPA_SIZE); c = cfg128();
    c.rows = 1; assert_int_equal(hda_sensor_check(&c), HDA_ERR_FPA_SIZE); c = cfg128();
    c.cols = HDA_FPA_MAX_COLS + 1; assert_int_equal(hda_sensor_check(&c), HDA_ERR_FPA_SIZE); c = cfg128();
    c.rows = HDA_FPA_MAX_ROWS + 1; assert_int_equal(hda_sensor_check(&c), HDA_ERR_FPA_SIZE); c = cfg128();
    c.f = 0; assert_int_equal(hda_sensor_check(&c), HDA_ERR_FOCAL); c = cfg128();
    c.f = -5; assert_int_equal(hda_sensor_check(&c), HDA_ERR_FOCAL); c = cfg128();
    c.f = NAN; assert_int_equal(hda_sensor_check(&c), HDA_ERR_FOCAL); c = cfg128();
    c.cx = -0.1; assert_int_equal(hda_sensor_check(&c), HDA_ERR_PRINCIPAL); c = cfg128();
    c.cy = 96.0; assert_int_equal(hda_sensor_check(&c), HDA_ERR_PRINCIPAL); c = cfg128();
    c.cx = INFINITY; assert_int_equal(hda_sensor_check(&c), HDA_ERR_PRINCIPAL); c = cfg128();
    c.range_min = -1; assert_int_equal(hda_sensor_check(&c), HDA_ERR_RANGE_LIMITS); c = cfg128();
    c.range_max = 0.5; assert_int_equal(hda_sensor_check(&c), HDA_ERR_RANGE_LIMITS); c = cfg128();
    c.range_max = NAN; assert_int_equal(hda_sensor_check(&c), HDA_ERR_RANGE_LIMITS); c = cfg128();
    c.beam_sigma_px = 0; assert_int_equal(hda_sensor_check(&c), HDA_ERR_BEAM); c = cfg128();
    c.beam_sigma_px = NAN; assert_int_equal(hda_sensor_check(&c), HDA_ERR_BEAM); c = cfg128();
    assert_int_equal(hda_sensor_init(NULL, &c), HDA_ERR_NULL);
    assert_int_equal(hda_sensor_init(&s, NULL), HDA_ERR_NULL);
}

static void test_rays(void **state)
{
    hda_sensor_cfg_t c = cfg128();
    hda_vec3_t r;
    uint32_t u, v;
    (void)state;
    c.cx = 64.0; /* principal point on a pixel centre */
    c.cy = 48.0;
    assert_int_equal(hda_sensor_init(&s, &c), HDA_OK);
    r = hda_sensor_ray(&s, 64, 48);
    assert_near(r.x, 0, 1e-7);
    assert_near(r.y, 0, 1e-7);
    assert_near(r.z, 1, 1e-7);
    /* corner pixel (0, 0): direction ((0-64)/f, (0-48)/f, 1) normalised */
    r = hda_sensor_ray(&s, 0, 0);
    {
        double n = sqrt(64.0 * 64.0 / (900.0 * 900.0) + 48.0 * 48.0 / (900.0 * 900.0) + 1.0);
        assert_near(r.x, -64.0 / 900.0 / n, 1e-7);
        assert_near(r.y, -48.0 / 900.0 / n, 1e-7);
        assert_near(r.z, 1.0 / n, 1e-7);
    }
    /* pixel corner (a, b) is at u = a - 1/2: corner (0,0) lies beyond pixel (0,0)'s centre */
    r = hda_sensor_corner(&s, 0, 0);
    {
        hda_vec3_t e = hda_sensor_dir(&c, -0.5, -0.5);
        assert_near(r.x, e.x, 1e-7);
        assert_near(r.y, e.y, 1e-7);
    }
    r = hda_sensor_corner(&s, 128, 96);
    {
        hda_vec3_t e = hda_sensor_dir(&c, 127.5, 95.5);
        assert_near(r.x, e.x, 1e-7);
        assert_near(r.y, e.y, 1e-7);
    }
    /* every ray is unit, and projecting r*ray gives back the pixel */
    for (v = 0; v < c.rows; v += 7) {
        for (u = 0; u < c.cols; u += 5) {
            double pu, pv;
            hda_vec3_t p = hda_sensor_point(&s, u, v, 500.0);
            r = hda_sensor_ray(&s, u, v);
            assert_near(hda_v3_norm(r), 1.0, 1e-6);
            assert_near(hda_v3_norm(p), 500.0, 1e-3);
            assert_int_equal(hda_sensor_project(&c, p, &pu, &pv), 1);
            assert_near(pu, u, 1e-4);
            assert_near(pv, v, 1e-4);
        }
    }
    {
        double pu, pv;
        assert_int_equal(hda_sensor_project(&c, hda_v3(1, 1, -1), &pu, &pv), 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_check_rejects),
        cmocka_unit_test(test_rays),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
