/* Unit tests of the HAA (fsw/src/haa/): analytic DEMs, hazard rules, lattice,
 * margin, aim point and divert, ranking, parameter checks. Expected sets are
 * computed independently here (brute-force footprint fits). */
#include "hda_test.h"
#include "hda/hda_haa.h"
#include "hda/hda_status.h"
#include "haa/haa_internal.h" /* haa_run: the all-exact reference mode */

#define R 64
#define C 64
#define CELL 0.1
#define RAD 0.8 /* m = 8 cells */
#define M 8
#define N (R * C)

static hda_haa_work_t work;
static float dem[N];
static uint16_t hits[N];
static uint8_t cls[N], safe[N];
static hda_haa_result_t res;
static const hda_grid_t grid = {0.0, 0.0, CELL, R, C};

static double deg(double d) { return d * M_PI / 180.0; }

static void params(hda_haa_params_t *p)
{
    hda_haa_params_default(p);
    p->radius_m = RAD;
    p->vehicle_pos.x = 3.2;
    p->vehicle_pos.y = 3.2;
    p->vehicle_pos.z = 100.0;
    p->divert_max_m = 100.0;
}

static void fill_plane(double a, double b, double d)
{
    int i, j;
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            dem[i * C + j] = (float)(a * (j + 0.5) * CELL + b * (i + 0.5) * CELL + d);
            hits[i * C + j] = 5;
        }
    }
}

static int run(const hda_haa_params_t *p, const uint16_t *h)
{
    return hda_haa_run(&work, &grid, dem, h, p, cls, safe, &res);
}

static int fits(int i, int j) { return i >= M && i < R - M && j >= M && j < C - M; }

static int in_fp(int di, int dj, double r) { return (di * di + dj * dj) * CELL * CELL <= r * r + 1e-9; }

/* Brute-force least-squares plane of the footprint at (ci, cj): z = a x + b y + d,
 * x, y in metres from the centre. Returns 0 when fewer than 3 cells. */
static int fit(int ci, int cj, double *a, double *b, double *d)
{
    double s[3][4] = {{0}};
    int di, dj, n = 0, r, c, k;
    for (di = -M - 1; di <= M + 1; di++) {
        for (dj = -M - 1; dj <= M + 1; dj++) {
            double x = dj * CELL, y = di * CELL, z, v[3];
            if (!in_fp(di, dj, RAD)) {
                continue;
            }
            z = dem[(ci + di) * C + cj + dj];
            if (!isfinite(z)) {
                continue;
            }
            v[0] = x;
            v[1] = y;
            v[2] = 1.0;
            for (r = 0; r < 3; r++) {
                for (c = 0; c < 3; c++) {
                    s[r][c] += v[r] * v[c];
                }
                s[r][3] += v[r] * z;
            }
            n++;
        }
    }
    if (n < 3) {
        return 0;
    }
    for (k = 0; k < 3; k++) { /* Gauss-Jordan, the matrix is SPD */
        double piv = s[k][k];
        for (c = 0; c < 4; c++) {
            s[k][c] /= piv;
        }
        for (r = 0; r < 3; r++) {
            if (r != k) {
                double f = s[r][k];
                for (c = 0; c < 4; c++) {
                    s[r][c] -= f * s[k][c];
                }
            }
        }
    }
    *a = s[0][3];
    *b = s[1][3];
    *d = s[2][3];
    return 1;
}

static int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* Expected ROCK/HOLE bits of every cell, independently. */
static void expected_heights(uint8_t *exp, double htol)
{
    int i, j;
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            int ci = clampi(i, M, R - 1 - M), cj = clampi(j, M, C - 1 - M);
            double a, b, d, h;
            exp[i * C + j] = 0;
            if (!isfinite(dem[i * C + j]) || !fit(ci, cj, &a, &b, &d)) {
                continue;
            }
            h = dem[i * C + j] - (a * (j - cj) * CELL + b * (i - ci) * CELL + d);
            exp[i * C + j] = (uint8_t)(h > htol ? HDA_CLASS_ROCK : (h < -htol ? HDA_CLASS_HOLE : 0));
        }
    }
}

/* Safe expected at (i, j): fits, slope ok, no hazard cell within r + margin. */
static int expected_safe(int i, int j, const uint8_t *hz, double slope_tol, double margin)
{
    double a, b, d;
    int di, dj, big = M + 10;
    if (!fits(i, j) || !fit(i, j, &a, &b, &d) || atan(hypot(a, b)) > slope_tol) {
        return 0;
    }
    for (di = -big; di <= big; di++) {
        for (dj = -big; dj <= big; dj++) {
            int ii = i + di, jj = j + dj;
            if (ii < 0 || jj < 0 || ii >= R || jj >= C || !in_fp(di, dj, RAD + margin)) {
                continue;
            }
            if (hz[ii * C + jj]) {
                return 0;
            }
        }
    }
    return 1;
}

/* ------------------------------------------------------------------ analytic DEMs */
static void test_flat_all_safe(void **state)
{
    hda_haa_params_t p;
    int i, j;
    (void)state;
    params(&p);
    fill_plane(0.02, -0.01, 5.0);
    assert_int_equal(run(&p, hits), HDA_OK);
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            if (fits(i, j)) {
                assert_int_equal(cls[i * C + j], HDA_CLASS_CLEAR);
                assert_int_equal(safe[i * C + j], HDA_SAFE_YES);
            } else {
                assert_int_equal(cls[i * C + j], HDA_CLASS_OUTSIDE);
                assert_int_equal(safe[i * C + j], HDA_SAFE_NA);
            }
        }
    }
    assert_int_equal(res.n_evaluated, (R - 2 * M) * (C - 2 * M));
    assert_int_equal(res.n_safe, res.n_evaluated);
    assert_int_equal(res.n_rock + res.n_hole + res.n_slope + res.n_lowconf, 0);
    assert_int_equal(res.n_outside, N - (R - 2 * M) * (C - 2 * M));
    assert_true(res.n_sites >= 1);
    assert_near(res.sites[0].slope_rad, atan(hypot(0.02, 0.01)), 1e-6);
    assert_near(res.sites[0].roughness_m, 0.0, 1e-5);
    assert_near(res.sites[0].confidence, 5.0, 1e-12);
    assert_near(res.sites[0].z, 0.02 * res.sites[0].x - 0.01 * res.sites[0].y + 5.0, 1e-5);
}

static void slope_plane(double slope_deg, double az_deg, int expect_safe)
{
    hda_haa_params_t p;
    double g = tan(deg(slope_deg));
    int i, j;
    params(&p);
    fill_plane(g * cos(deg(az_deg)), g * sin(deg(az_deg)), 1.0);
    assert_int_equal(run(&p, NULL), HDA_OK);
    for (i = M; i < R - M; i++) {
        for (j = M; j < C - M; j++) {
            assert_int_equal(cls[i * C + j], expect_safe ? HDA_CLASS_CLEAR : HDA_CLASS_SLOPE);
            assert_int_equal(safe[i * C + j], expect_safe ? HDA_SAFE_YES : HDA_SAFE_NO);
        }
    }
    assert_int_equal(res.n_safe, expect_safe ? res.n_evaluated : 0u);
    assert_int_equal(res.n_rock + res.n_hole, 0);
}

static void test_slope_10_5_hazardous(void **state)
{
    (void)state;
    slope_plane(10.5, 0.0, 0);
    slope_plane(10.5, 37.0, 0);
    slope_plane(10.5, 270.0, 0);
}

static void test_slope_9_5_safe(void **state)
{
    (void)state;
    slope_plane(9.5, 0.0, 1);
    slope_plane(9.5, 123.0, 1);
}

static void feature_case(double height)
{
    hda_haa_params_t p;
    uint8_t exp[N];
    int i, j, n_feat = 0, n_safe = 0;
    params(&p);
    fill_plane(0.0, 0.0, 2.0);
    for (i = 30; i <= 32; i++) {
        for (j = 40; j <= 42; j++) {
            dem[i * C + j] = (float)(2.0 + height);
        }
    }
    expected_heights(exp, p.h_tol_m);
    assert_int_equal(run(&p, hits), HDA_OK);
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            uint8_t got = cls[i * C + j] & (HDA_CLASS_ROCK | HDA_CLASS_HOLE);
            int es;
            assert_int_equal(got, exp[i * C + j]);
            n_feat += exp[i * C + j] != 0;
            if (fits(i, j)) {
                es = expected_safe(i, j, exp, p.slope_tol_rad, 0.0);
                assert_int_equal(safe[i * C + j], es ? HDA_SAFE_YES : HDA_SAFE_NO);
                n_safe += es;
            }
        }
    }
    assert_int_equal(n_feat, 9); /* the box, exactly */
    for (i = 30; i <= 32; i++) {
        for (j = 40; j <= 42; j++) {
            assert_int_equal(cls[i * C + j], height > 0 ? HDA_CLASS_ROCK : HDA_CLASS_HOLE);
        }
    }
    /* no safe footprint touches the box */
    for (i = M; i < R - M; i++) {
        for (j = M; j < C - M; j++) {
            int di, dj, touches = 0;
            for (di = 30 - i; di <= 32 - i; di++) {
                for (dj = 40 - j; dj <= 42 - j; dj++) {
                    touches |= in_fp(di, dj, RAD);
                }
            }
            if (touches) {
                assert_int_equal(safe[i * C + j], HDA_SAFE_NO);
            }
        }
    }
    assert_int_equal(res.n_safe, (uint32_t)n_safe);
}

static void test_box_rock(void **state)
{
    (void)state;
    feature_case(0.5);
}

static void test_box_hole(void **state)
{
    (void)state;
    feature_case(-0.5);
}

static void test_lowconf_always_hazardous(void **state)
{
    hda_haa_params_t p;
    int i, j;
    (void)state;
    params(&p);
    p.c_req = 3;
    fill_plane(0.0, 0.0, 0.0);
    hits[20 * C + 20] = 2;    /* below c_req */
    hits[45 * C + 30] = 0;    /* no hit */
    hits[2 * C + 2] = 1;      /* outside any footprint centre, still labelled */
    dem[40 * C + 50] = NAN;   /* no data */
    assert_int_equal(run(&p, hits), HDA_OK);
    assert_true(cls[20 * C + 20] & HDA_CLASS_LOWCONF);
    assert_true(cls[45 * C + 30] & HDA_CLASS_LOWCONF);
    assert_true(cls[2 * C + 2] & HDA_CLASS_LOWCONF);
    assert_true(cls[40 * C + 50] & HDA_CLASS_LOWCONF);
    assert_int_equal(res.n_lowconf, 4);
    for (i = M; i < R - M; i++) {
        for (j = M; j < C - M; j++) {
            int near = in_fp(i - 20, j - 20, RAD) || in_fp(i - 45, j - 30, RAD) || in_fp(i - 40, j - 50, RAD);
            assert_int_equal(safe[i * C + j], near ? HDA_SAFE_NO : HDA_SAFE_YES);
        }
    }
    /* hits NULL = full confidence: only the no-data cell */
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_int_equal(res.n_lowconf, 1);
}

static void test_edge_rule(void **state)
{
    hda_haa_params_t p;
    uint8_t exp[N];
    int i, j;
    (void)state;
    params(&p);
    fill_plane(0.05, 0.03, 0.0);
    dem[0] += 0.5f;                      /* corner rock: plane of the footprint at (M, M) */
    dem[(R - 1) * C + 30] -= 0.5f;       /* hole on the north edge */
    expected_heights(exp, p.h_tol_m);
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_int_equal(cls[0], HDA_CLASS_ROCK | HDA_CLASS_OUTSIDE);
    assert_int_equal(cls[(R - 1) * C + 30], HDA_CLASS_HOLE | HDA_CLASS_OUTSIDE);
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            assert_int_equal(cls[i * C + j] & (HDA_CLASS_ROCK | HDA_CLASS_HOLE), exp[i * C + j]);
            assert_int_equal((cls[i * C + j] & HDA_CLASS_OUTSIDE) != 0, !fits(i, j));
            if (fits(i, j)) {
                assert_int_equal(safe[i * C + j], expected_safe(i, j, exp, p.slope_tol_rad, 0.0) ? 1 : 0);
            } else {
                assert_int_equal(safe[i * C + j], HDA_SAFE_NA);
            }
        }
    }
}

static void test_step_lattice(void **state)
{
    hda_haa_params_t p;
    int i, j, n = 0;
    (void)state;
    params(&p);
    p.step = 4;
    fill_plane(0.0, 0.0, 0.0);
    dem[33 * C + 33] = 1.0f;
    assert_int_equal(run(&p, NULL), HDA_OK);
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            int on = fits(i, j) && (i - M) % 4 == 0 && (j - M) % 4 == 0;
            if (!on) {
                assert_int_equal(safe[i * C + j], HDA_SAFE_NA);
            } else {
                assert_int_equal(safe[i * C + j], in_fp(i - 33, j - 33, RAD) ? HDA_SAFE_NO : HDA_SAFE_YES);
                n++;
            }
        }
    }
    assert_int_equal(res.n_evaluated, (uint32_t)n);
    assert_int_equal(n, 12 * 12);
    /* classification is per cell whatever the step */
    assert_int_equal(cls[33 * C + 33], HDA_CLASS_ROCK);
    /* margins count lattice neighbours: an interior lattice node far from the rock has 8 */
    for (i = 0; i < (int)res.n_sites; i++) {
        assert_int_equal((res.sites[i].row - M) % 4, 0);
        assert_int_equal((res.sites[i].col - M) % 4, 0);
    }
}

static void test_margin(void **state)
{
    hda_haa_params_t p;
    uint8_t exp[N];
    int i, j;
    (void)state;
    params(&p);
    fill_plane(0.0, 0.0, 0.0);
    dem[32 * C + 32] = 1.0f;
    expected_heights(exp, p.h_tol_m);
    p.margin_m = 0.3;
    assert_int_equal(run(&p, NULL), HDA_OK);
    for (i = M; i < R - M; i++) {
        for (j = M; j < C - M; j++) {
            assert_int_equal(safe[i * C + j], expected_safe(i, j, exp, p.slope_tol_rad, 0.3) ? 1 : 0);
        }
    }
    /* 10 cells east: outside r = 0.8 m, inside r + margin = 1.1 m */
    assert_int_equal(safe[32 * C + 42], HDA_SAFE_NO);
    assert_int_equal(safe[32 * C + 44], HDA_SAFE_YES);
    p.margin_m = 0.0;
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_int_equal(safe[32 * C + 42], HDA_SAFE_YES);
    assert_int_equal(safe[32 * C + 40], HDA_SAFE_NO);
}

/* ------------------------------------------------------------------ sites */
static void test_aim_and_divert(void **state)
{
    hda_haa_params_t p;
    double tilt = deg(20.0), ax, ay;
    uint32_t k, i, j, n_in = 0;
    (void)state;
    params(&p);
    fill_plane(0.0, 0.0, 0.0);
    /* boresight tilted 20 deg from nadir toward +x: rotation of pi about x, then tilt about y */
    {
        hda_quat_t down = {0.0, 1.0, 0.0, 0.0};
        hda_quat_t ty = {cos(-tilt / 2), 0.0, sin(-tilt / 2), 0.0};
        p.vehicle_att = hda_q_mul(ty, down);
    }
    p.vehicle_pos.x = 1.0;
    p.vehicle_pos.y = 4.0;
    p.vehicle_pos.z = 5.0;
    p.divert_max_m = 0.9;
    p.w_rough = p.w_slope = p.w_margin = 0.0;
    p.w_divert = 1.0;
    p.n_sites = 4;
    assert_int_equal(run(&p, NULL), HDA_OK);
    {
        hda_vec3_t d = hda_q_rotate(p.vehicle_att, hda_v3(0, 0, 1));
        assert_true(d.z < 0.0);
        ax = 1.0 + 5.0 * d.x / -d.z;
        ay = 4.0 + 5.0 * d.y / -d.z;
    }
    assert_near(ax, 1.0 + 5.0 * tan(tilt), 1e-9);
    assert_near(res.aim_x, ax, 1e-9);
    assert_near(res.aim_y, ay, 1e-9);
    for (i = M; i < R - M; i++) {
        for (j = M; j < C - M; j++) {
            double dx = (j + 0.5) * CELL - ax, dy = (i + 0.5) * CELL - ay;
            n_in += sqrt(dx * dx + dy * dy) <= 0.9;
        }
    }
    assert_int_equal(res.n_candidates, n_in);
    assert_true(res.n_sites >= 1);
    for (k = 0; k < res.n_sites; k++) {
        assert_true(res.sites[k].divert_m <= 0.9);
        assert_near(res.sites[k].divert_m, hypot(res.sites[k].x - ax, res.sites[k].y - ay), 1e-12);
        assert_near(res.sites[k].score, res.sites[k].divert_m / 0.9, 1e-12);
    }
    /* the first site is the node closest to the aim point */
    assert_true(res.sites[0].divert_m <= CELL * 0.7072);
    /* divert limit excluding the whole DEM: no candidate */
    p.vehicle_pos.x = 50.0;
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_int_equal(res.n_candidates, 0);
    assert_int_equal(res.n_sites, 0);
}

static void test_ranking_and_separation(void **state)
{
    hda_haa_params_t p;
    uint32_t a, b;
    (void)state;
    params(&p);
    fill_plane(0.0, 0.0, 0.0);
    p.w_rough = p.w_slope = p.w_divert = 0.0;
    p.w_margin = 1.0;
    p.n_sites = HDA_MAX_SITES;
    assert_int_equal(run(&p, NULL), HDA_OK);
    /* all nodes with 8 safe neighbours tie at 0: (row, col) order, 2 r apart */
    assert_int_equal(res.sites[0].row, M + 1);
    assert_int_equal(res.sites[0].col, M + 1);
    assert_int_equal(res.sites[1].row, M + 1);
    assert_int_equal(res.sites[1].col, M + 1 + 16);
    for (a = 0; a < res.n_sites; a++) {
        if (a > 0) {
            assert_true(res.sites[a].score >= res.sites[a - 1].score);
        }
        for (b = 0; b < a; b++) {
            double dx = res.sites[a].x - res.sites[b].x, dy = res.sites[a].y - res.sites[b].y;
            assert_true(dx * dx + dy * dy >= 4 * RAD * RAD - 1e-9);
        }
    }
    /* roughness ranks: a rough patch is chosen last */
    {
        int i, j;
        uint32_t seed = 7u;
        fill_plane(0.0, 0.0, 0.0);
        for (i = 0; i < R; i++) {
            for (j = 0; j < C; j++) {
                seed = seed * 1103515245u + 12345u;
                dem[i * C + j] = (float)((j < 32 ? 0.002 : 0.05) * ((double)(seed >> 16) / 65536.0 - 0.5));
            }
        }
        p.w_margin = 0.0;
        p.w_rough = 1.0;
        p.n_sites = 3;
        assert_int_equal(run(&p, NULL), HDA_OK);
        for (a = 0; a < res.n_sites; a++) {
            assert_true(res.sites[a].col < 32);
            assert_true(res.sites[a].roughness_m < 0.003);
        }
    }
}

/* ------------------------------------------------------------------ site clearance
 * A one-cell rock 1 m high at cell (32, 32) on level ground: the footprints (r = 8 cells) that hold
 * it, centres with di^2 + dj^2 <= 64 cells^2, are the only unsafe nodes. Scores by divert only, the
 * aim point on node (32, 41), one cell from the unsafe disk. Expected sites from a brute-force
 * clearance (the nearest unsafe centre over all nodes) and the greedy rule written here. */
#define CL_I 32
#define CL_J 32
static int cl_unsafe(int i, int j)
{
    return fits(i, j) && (i - CL_I) * (i - CL_I) + (j - CL_J) * (j - CL_J) <= M * M;
}

/* Least di^2 + dj^2 from (i, j) to an unsafe node (brute force over the map), -1: none. */
static int cl_d2(int i, int j)
{
    int a, b, best = -1;
    for (a = 0; a < R; a++) {
        for (b = 0; b < C; b++) {
            int d2 = (a - i) * (a - i) + (b - j) * (b - j);
            if (cl_unsafe(a, b) && (best < 0 || d2 < best)) {
                best = d2;
            }
        }
    }
    return best;
}

static void clearance_scene(hda_haa_params_t *p, double clear_m, uint32_t n_sites)
{
    params(p);
    fill_plane(0.0, 0.0, 0.0);
    dem[CL_I * C + CL_J] = 1.0f;
    p->w_rough = p->w_slope = p->w_margin = 0.0;
    p->w_divert = 1.0;
    p->vehicle_pos.x = (41 + 0.5) * CELL;
    p->vehicle_pos.y = (CL_I + 0.5) * CELL;
    p->clear_m = clear_m;
    p->n_sites = n_sites;
}

/* The sites the rule gives: least divert (C's expression), then (row, col); clearance >= clear_m
 * ((d2 s^2 >= clear^2 - 1e-9); 2 r apart. */
static uint32_t cl_expected(const hda_haa_params_t *p, int *ei, int *ej, uint32_t n_max)
{
    static double sc[N];
    static uint8_t used[N];
    uint32_t n = 0u;
    int i, j, k;
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            double x = grid.x0 + ((double)j + 0.5) * CELL, y = grid.y0 + ((double)i + 0.5) * CELL;
            double dx = x - res.aim_x, dy = y - res.aim_y;
            int d2 = cl_d2(i, j);
            used[i * C + j] = 0;
            sc[i * C + j] = sqrt(dx * dx + dy * dy) / p->divert_max_m;
            if (!fits(i, j) || cl_unsafe(i, j) || (d2 >= 0 && (double)d2 * CELL * CELL < p->clear_m * p->clear_m - 1e-9)) {
                used[i * C + j] = 1; /* not a candidate */
            }
        }
    }
    while (n < n_max) {
        int bi = -1, bj = -1;
        for (i = 0; i < R; i++) {
            for (j = 0; j < C; j++) {
                int ok = !used[i * C + j];
                for (k = 0; ok && k < (int)n; k++) {
                    int d2 = (i - ei[k]) * (i - ei[k]) + (j - ej[k]) * (j - ej[k]);
                    ok = (double)d2 * CELL * CELL >= 4.0 * RAD * RAD - 1e-9;
                }
                if (ok && (bi < 0 || sc[i * C + j] < sc[bi * C + bj])) {
                    bi = i;
                    bj = j;
                }
            }
        }
        if (bi < 0) {
            break;
        }
        ei[n] = bi;
        ej[n] = bj;
        n++;
    }
    return n;
}

static void test_clearance_site_moved(void **state)
{
    hda_haa_params_t p;
    int ei[HDA_MAX_SITES], ej[HDA_MAX_SITES], i, j;
    uint32_t k, n;
    (void)state;
    /* the scene is what the comment says */
    clearance_scene(&p, 0.0, 1u);
    assert_int_equal(run(&p, NULL), HDA_OK);
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            if (fits(i, j)) {
                assert_int_equal(safe[i * C + j], cl_unsafe(i, j) ? HDA_SAFE_NO : HDA_SAFE_YES);
            }
        }
    }
    /* no clearance asked: the node at the aim point, one cell from the unsafe disk; its clearance
     * reported exactly, 0.1 m */
    assert_int_equal(res.n_sites, 1);
    assert_int_equal(res.sites[0].row, CL_I);
    assert_int_equal(res.sites[0].col, 41);
    assert_true(res.sites[0].clearance_m == sqrt(1.0) * CELL);
    /* 0.35, 0.6, 1.05 m asked: five sites each, moved away from the disk as the brute force gives them,
     * each with its clearance reported */
    {
        static const double clears[] = { 0.35, 0.6, 1.05 };
        uint32_t c;
        for (c = 0; c < 3u; c++) {
            clearance_scene(&p, clears[c], 5u);
            assert_int_equal(run(&p, NULL), HDA_OK);
            n = cl_expected(&p, ei, ej, 5u);
            assert_true(n >= 3u);
            assert_int_equal(res.n_sites, n);
            for (k = 0; k < n; k++) {
                int d2 = cl_d2(ei[k], ej[k]);
                assert_int_equal(res.sites[k].row, ei[k]);
                assert_int_equal(res.sites[k].col, ej[k]);
                assert_true(d2 > 0);
                assert_true(res.sites[k].clearance_m ==
                            ((double)d2 * CELL * CELL <= (p.clear_m + RAD) * (p.clear_m + RAD) + 1e-9
                                 ? sqrt((double)d2) * CELL : p.clear_m + RAD));
                assert_true(res.sites[k].clearance_m >= clears[c] - 1e-12);
            }
            if (c == 0u) {
                /* by hand: (30, 43) and (34, 43) are the nearest to the aim (sqrt 8 cells) with
                 * sqrt 13 cells (0.36 m) to the unsafe node (32, 40); the lower row wins the tie */
                assert_int_equal(res.sites[0].row, 30);
                assert_int_equal(res.sites[0].col, 43);
                assert_true(res.sites[0].clearance_m == sqrt(13.0) * CELL);
            }
        }
    }
    /* the candidates are all safe nodes within the divert limit, whatever the clearance */
    clearance_scene(&p, 0.0, 1u);
    assert_int_equal(run(&p, NULL), HDA_OK);
    n = res.n_candidates;
    clearance_scene(&p, 1.05, 1u);
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_int_equal(res.n_candidates, n);
    assert_true(work.n_clear_rej > 0u);
    /* a clearance no node has (the map is 6.4 m wide): no site, and not an error */
    clearance_scene(&p, 6.3, 5u);
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_int_equal(res.n_sites, 0);
    /* no unsafe node within clear_m + radius_m: that radius reported */
    params(&p);
    fill_plane(0.0, 0.0, 0.0);
    p.clear_m = 0.6;
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_true(res.n_sites >= 1u);
    assert_true(res.sites[0].clearance_m == 0.6 + RAD);
}

/* The clearance on the step lattice: only lattice nodes are classified, so only they count. */
static void test_clearance_step_lattice(void **state)
{
    hda_haa_params_t p;
    int ei[HDA_MAX_SITES], ej[HDA_MAX_SITES];
    uint32_t k, n;
    (void)state;
    clearance_scene(&p, 0.45, 3u);
    p.step = 3u;
    assert_int_equal(run(&p, NULL), HDA_OK);
    n = cl_expected(&p, ei, ej, 0u); /* sets the aim scores only */
    (void)n;
    for (k = 0; k < res.n_sites; k++) {
        int i = (int)res.sites[k].row, j = (int)res.sites[k].col, a, b, best = -1;
        assert_int_equal((i - M) % 3, 0);
        assert_int_equal((j - M) % 3, 0);
        for (a = M; a < R - M; a += 3) {
            for (b = M; b < C - M; b += 3) {
                int d2 = (a - i) * (a - i) + (b - j) * (b - j);
                if (cl_unsafe(a, b) && (best < 0 || d2 < best)) {
                    best = d2;
                }
            }
        }
        assert_true(best > 0);
        assert_true((double)best * CELL * CELL >= 0.45 * 0.45 - 1e-9);
        assert_true(res.sites[k].clearance_m == sqrt((double)best) * CELL);
    }
    assert_true(res.n_sites >= 1u);
}

static void test_deterministic(void **state)
{
    hda_haa_params_t p;
    static uint8_t cls2[N], safe2[N];
    hda_haa_result_t r2;
    int i;
    (void)state;
    params(&p);
    for (i = 0; i < N; i++) {
        dem[i] = (float)(0.3 * sin(i * 0.011) + 0.2 * cos(i * 0.37));
    }
    assert_int_equal(run(&p, NULL), HDA_OK);
    memcpy(cls2, cls, N);
    memcpy(safe2, safe, N);
    r2 = res;
    assert_int_equal(run(&p, NULL), HDA_OK);
    assert_memory_equal(cls, cls2, N);
    assert_memory_equal(safe, safe2, N);
    assert_memory_equal(&res, &r2, sizeof res);
}


/* ------------------------------------------------------------------ certified fast path
 * The planes of the fast path come from quantised heights (integer moments)
 * with a bound of their error; every decision the bound cannot settle, and
 * every score the ranking needs, is taken on the exact plane. The result must
 * equal the reference mode (every plane exact, the formulas of the previous
 * double-precision sliding sums) bit for bit: maps, sites, scores, counts. */
static uint8_t cls_ref[N], safe_ref[N];
static uint32_t rng = 2463534242u;

static double urnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return (double)(rng >> 8) / 16777216.0;
}

static void compare_modes(const hda_haa_params_t *p, const uint16_t *h)
{
    hda_haa_result_t r1;
    assert_int_equal(haa_run(&work, &grid, dem, h, p, cls_ref, safe_ref, &r1, 1u), HDA_OK);
    assert_int_equal(haa_run(&work, &grid, dem, h, p, cls, safe, &res, 0u), HDA_OK);
    assert_memory_equal(cls, cls_ref, N);
    assert_memory_equal(safe, safe_ref, N);
    assert_int_equal(res.n_sites, r1.n_sites);
    assert_memory_equal(&res, &r1, sizeof res);
}

/* Terrain: tilt, roughness, box rocks and holes, optional no-data patches. */
static void random_dem(double rough, int nodata)
{
    int i, j, k;
    double a = 0.1 * (urnd() - 0.5), b = 0.1 * (urnd() - 0.5);
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            dem[i * C + j] = (float)(a * j * CELL + b * i * CELL + 3.0 + rough * (urnd() - 0.5) +
                                     0.05 * sin(0.7 * j) * cos(0.4 * i));
            hits[i * C + j] = (uint16_t)((urnd() < 0.995) ? 4 : 0);
        }
    }
    for (k = 0; k < 12; k++) {
        int ci = (int)(urnd() * R), cj = (int)(urnd() * C), rr = 1 + (int)(urnd() * 3);
        double hgt = (k % 3 == 0) ? -0.4 : 0.15 + 0.3 * urnd();
        for (i = ci - rr; i <= ci + rr; i++) {
            for (j = cj - rr; j <= cj + rr; j++) {
                if (i >= 0 && j >= 0 && i < R && j < C) {
                    dem[i * C + j] += (float)hgt;
                }
            }
        }
    }
    for (k = 0; k < nodata; k++) {
        int ci = (int)(urnd() * R), cj = (int)(urnd() * C);
        for (i = ci; i < ci + 3 && i < R; i++) {
            for (j = cj; j < cj + 2 && j < C; j++) {
                dem[i * C + j] = NAN;
            }
        }
    }
}

static void test_fast_equals_exact_random(void **state)
{
    hda_haa_params_t p;
    int t;
    (void)state;
    for (t = 0; t < 12; t++) {
        params(&p);
        random_dem(0.02 + 0.04 * (t % 3), (t % 4 == 3) ? 6 : 0);
        p.margin_m = (t % 2) ? 0.1 : 0.0;
        p.step = (t % 5 == 4) ? 3u : 1u;
        p.c_req = (t % 3 == 2) ? 3u : 1u;
        p.h_tol_m = 0.12 + 0.02 * (t % 4);
        p.n_sites = 8;
        p.clear_m = 0.15 * (double)(t % 4); /* 0 (none) .. 0.45 m */
        compare_modes(&p, (t % 6 == 5) ? NULL : hits);
        print_message("    random %d: %u exact planes, %u exact scores, %u candidates\n", t, work.n_exact_plane,
                      work.n_exact_rank, res.n_candidates);
    }
}

/* Heights and slopes at the tolerances, closer than the quantum: the fast path
 * must hand these to the exact planes. Single-cell bumps on a level plane
 * (the cell's height above its own footprint plane is b (1 - 1/n)) on
 * consecutive floats around the tolerance, and planes of slope within 1e-7 of
 * the tolerance. */
static void test_fast_equals_exact_thresholds(void **state)
{
    hda_haa_params_t p;
    int i, j, k, n_rock = 0;
    uint32_t mm, nfp;
    float b0;
    (void)state;
    params(&p);
    fill_plane(0.0, 0.0, 0.0);
    assert_int_equal(haa_shape(p.radius_m, CELL, NULL, &mm, &nfp), HDA_OK);
    b0 = (float)(p.h_tol_m * (double)nfp / (double)(nfp - 1u));
    for (k = 0; k < 16; k++) { /* 16 consecutive floats, the 8th nearest the tolerance */
        int ci = M + 2 + (k / 4) * 12, cj = M + 2 + (k % 4) * 12;
        float b = b0;
        for (i = 0; i < k - 8; i++) {
            b = nextafterf(b, 1.0f);
        }
        for (i = 0; i < 8 - k; i++) {
            b = nextafterf(b, 0.0f);
        }
        dem[ci * C + cj] = b;
    }
    compare_modes(&p, hits);
    for (i = 0; i < N; i++) {
        n_rock += (cls[i] & HDA_CLASS_ROCK) != 0u;
    }
    assert_true(n_rock > 2 && n_rock < 14); /* the tolerance falls among the bumps */
    print_message("    bumps: %d rocks, %u exact planes, %u exact scores\n", n_rock, work.n_exact_plane,
                  work.n_exact_rank);
    for (k = -3; k <= 3; k++) {
        double g = tan(p.slope_tol_rad) + k * 1.0e-7;
        fill_plane(g * 0.6, g * 0.8, 1.0);
        compare_modes(&p, NULL);
        print_message("    slope %+d: %u exact planes, %u exact scores\n", k, work.n_exact_plane, work.n_exact_rank);
    }
    /* ties: a level plane, every score from margin and divert alone */
    fill_plane(0.0, 0.0, 0.0);
    p.vehicle_pos.x = 3.15; /* the aim between nodes: symmetric diverts */
    p.vehicle_pos.y = 3.15;
    compare_modes(&p, NULL);
    for (i = 0; i < (int)res.n_sites; i++) { /* greedy order: score, then row, then column */
        for (j = i + 1; j < (int)res.n_sites; j++) {
            assert_true(res.sites[i].score <= res.sites[j].score);
        }
    }
}

/* A large height range (a tall spike): a coarse quantum; still exact. */
static void test_fast_equals_exact_wide_range(void **state)
{
    hda_haa_params_t p;
    (void)state;
    params(&p);
    random_dem(0.03, 0);
    dem[20 * C + 30] = 500.0f;
    dem[40 * C + 10] = -200.0f;
    compare_modes(&p, hits);
    print_message("    wide range: %u exact planes, %u exact scores\n", work.n_exact_plane, work.n_exact_rank);
}

/* ------------------------------------------------------------------ parameters */
static void test_bad_params(void **state)
{
    hda_haa_params_t p, q;
    hda_grid_t g = grid;
    (void)state;
    params(&p);
    fill_plane(0, 0, 0);
    assert_int_equal(hda_haa_check_params(&p, &grid), HDA_OK);
    assert_int_equal(hda_haa_check_params(NULL, &grid), HDA_ERR_NULL);
    assert_int_equal(hda_haa_check_params(&p, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_haa_run(NULL, &grid, dem, NULL, &p, cls, safe, &res), HDA_ERR_NULL);
    assert_int_equal(hda_haa_run(&work, NULL, dem, NULL, &p, cls, safe, &res), HDA_ERR_NULL);
    assert_int_equal(hda_haa_run(&work, &grid, NULL, NULL, &p, cls, safe, &res), HDA_ERR_NULL);
    assert_int_equal(hda_haa_run(&work, &grid, dem, NULL, NULL, cls, safe, &res), HDA_ERR_NULL);
    assert_int_equal(hda_haa_run(&work, &grid, dem, NULL, &p, NULL, safe, &res), HDA_ERR_NULL);
    assert_int_equal(hda_haa_run(&work, &grid, dem, NULL, &p, cls, NULL, &res), HDA_ERR_NULL);
    assert_int_equal(hda_haa_run(&work, &grid, dem, NULL, &p, cls, safe, NULL), HDA_ERR_NULL);
    hda_haa_params_default(NULL); /* no crash */

#define BAD(field, value, code) \
    do { \
        q = p; \
        q.field = value; \
        assert_int_equal(hda_haa_check_params(&q, &grid), code); \
        assert_int_equal(hda_haa_run(&work, &grid, dem, NULL, &q, cls, safe, &res), code); \
    } while (0)
    BAD(radius_m, 0.0, HDA_ERR_HAA_RADIUS);
    BAD(radius_m, -1.0, HDA_ERR_HAA_RADIUS);
    BAD(radius_m, NAN, HDA_ERR_HAA_RADIUS);
    BAD(radius_m, INFINITY, HDA_ERR_HAA_RADIUS);
    BAD(radius_m, 0.05, HDA_ERR_HAA_RADIUS);                 /* below one cell */
    BAD(radius_m, 3.2, HDA_ERR_HAA_RADIUS);                  /* footprint 65 > 64 cells */
    BAD(margin_m, -0.1, HDA_ERR_HAA_RADIUS);
    BAD(margin_m, NAN, HDA_ERR_HAA_RADIUS);
    BAD(margin_m, 100.0, HDA_ERR_HAA_RADIUS);
    BAD(h_tol_m, -0.3, HDA_ERR_HAA_TOL);
    BAD(h_tol_m, 0.0, HDA_ERR_HAA_TOL);
    BAD(h_tol_m, NAN, HDA_ERR_HAA_TOL);
    BAD(slope_tol_rad, -0.1, HDA_ERR_HAA_TOL);
    BAD(slope_tol_rad, NAN, HDA_ERR_HAA_TOL);
    BAD(slope_tol_rad, 2.0, HDA_ERR_HAA_TOL);
    BAD(c_req, 70000u, HDA_ERR_HAA_CONF);
    BAD(step, 0u, HDA_ERR_HAA_STEP);
    BAD(step, 1000u, HDA_ERR_HAA_STEP);
    BAD(vehicle_pos.x, NAN, HDA_ERR_HAA_STATE);
    BAD(vehicle_pos.z, INFINITY, HDA_ERR_HAA_STATE);
    BAD(vehicle_pos.z, -1.0, HDA_ERR_HAA_STATE);
    BAD(vehicle_att.w, 0.5, HDA_ERR_HAA_STATE);              /* not unit */
    BAD(vehicle_att.x, NAN, HDA_ERR_HAA_STATE);
    {
        q = p;
        q.vehicle_att = hda_q_identity(); /* boresight up */
        assert_int_equal(hda_haa_check_params(&q, &grid), HDA_ERR_HAA_STATE);
        q.vehicle_att.w = cos(M_PI / 4); /* 90 deg about x: horizontal */
        q.vehicle_att.x = sin(M_PI / 4);
        assert_int_equal(hda_haa_check_params(&q, &grid), HDA_ERR_HAA_STATE);
    }
    BAD(divert_max_m, 0.0, HDA_ERR_HAA_DIVERT);
    BAD(divert_max_m, -5.0, HDA_ERR_HAA_DIVERT);
    BAD(divert_max_m, NAN, HDA_ERR_HAA_DIVERT);
    BAD(w_rough, -1.0, HDA_ERR_HAA_WEIGHTS);
    BAD(w_slope, NAN, HDA_ERR_HAA_WEIGHTS);
    BAD(w_margin, INFINITY, HDA_ERR_HAA_WEIGHTS);
    BAD(w_divert, -0.5, HDA_ERR_HAA_WEIGHTS);
    {
        q = p;
        q.w_rough = q.w_slope = q.w_margin = q.w_divert = 0.0;
        assert_int_equal(hda_haa_check_params(&q, &grid), HDA_ERR_HAA_WEIGHTS);
    }
    BAD(n_sites, 0u, HDA_ERR_HAA_SITES);
    BAD(n_sites, HDA_MAX_SITES + 1u, HDA_ERR_HAA_SITES);
    BAD(clear_m, -0.01, HDA_ERR_HAA_CLEAR);
    BAD(clear_m, NAN, HDA_ERR_HAA_CLEAR);
    BAD(clear_m, INFINITY, HDA_ERR_HAA_CLEAR);
    BAD(clear_m, HDA_HAA_MAX_RADIUS_CELLS * CELL + 0.01, HDA_ERR_HAA_CLEAR); /* window beyond 64 cells */
    {
        q = p;
        q.clear_m = HDA_HAA_MAX_RADIUS_CELLS * CELL; /* the largest accepted */
        assert_int_equal(hda_haa_check_params(&q, &grid), HDA_OK);
        q.clear_m = 0.0; /* none required */
        assert_int_equal(hda_haa_check_params(&q, &grid), HDA_OK);
        assert_string_equal(hda_status_str(HDA_ERR_HAA_CLEAR), "HDA_ERR_HAA_CLEAR");
        hda_haa_params_default(&q);
        assert_true(q.clear_m == HDA_HAA_CLEAR_REQ_M + HDA_HAA_CLEAR_POS_M);
        assert_true(fabs(q.clear_m - 0.6) < 1e-15);
    }
#undef BAD
    /* grid */
    g.cell = 0.0;
    assert_int_equal(hda_haa_check_params(&p, &g), HDA_ERR_CELL_SIZE);
    g = grid;
    g.rows = 0;
    assert_int_equal(hda_haa_check_params(&p, &g), HDA_ERR_GRID_SIZE);
    g = grid;
    g.cols = HDA_DEM_MAX_COLS + 1;
    assert_int_equal(hda_haa_check_params(&p, &g), HDA_ERR_GRID_SIZE);
    g = grid;
    g.x0 = NAN;
    assert_int_equal(hda_haa_check_params(&p, &g), HDA_ERR_GRID_ORIGIN);
    /* radius beyond HDA_HAA_MAX_RADIUS_CELLS on a tiny cell size */
    g = grid;
    g.cell = RAD / (HDA_HAA_MAX_RADIUS_CELLS + 1.5);
    assert_int_equal(hda_haa_check_params(&p, &g), HDA_ERR_HAA_RADIUS);
    /* empty DEM */
    {
        int i;
        for (i = 0; i < N; i++) {
            dem[i] = NAN;
        }
        assert_int_equal(run(&p, NULL), HDA_ERR_DEM_EMPTY);
    }
}

static void test_sizes(void **state)
{
    (void)state;
    assert_int_equal(hda_haa_work_size(), sizeof(hda_haa_work_t));
    assert_true(hda_haa_work_size() < 64u * 1024u * 1024u);
    assert_int_equal(hda_haa_struct_size(0), sizeof(hda_grid_t));
    assert_int_equal(hda_haa_struct_size(1), sizeof(hda_haa_params_t));
    assert_int_equal(hda_haa_struct_size(2), sizeof(hda_haa_site_t));
    assert_int_equal(hda_haa_struct_size(3), sizeof(hda_haa_result_t));
    assert_int_equal(hda_haa_struct_size(4), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flat_all_safe),
        cmocka_unit_test(test_slope_10_5_hazardous),
        cmocka_unit_test(test_slope_9_5_safe),
        cmocka_unit_test(test_box_rock),
        cmocka_unit_test(test_box_hole),
        cmocka_unit_test(test_lowconf_always_hazardous),
        cmocka_unit_test(test_edge_rule),
        cmocka_unit_test(test_step_lattice),
        cmocka_unit_test(test_margin),
        cmocka_unit_test(test_aim_and_divert),
        cmocka_unit_test(test_ranking_and_separation),
        cmocka_unit_test(test_clearance_site_moved),
        cmocka_unit_test(test_clearance_step_lattice),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_fast_equals_exact_random),
        cmocka_unit_test(test_fast_equals_exact_thresholds),
        cmocka_unit_test(test_fast_equals_exact_wide_range),
        cmocka_unit_test(test_bad_params),
        cmocka_unit_test(test_sizes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
