/*
 * Benchmark of the super-resolution stage: back-projection of a 128 x 128
 * frame at 500 m altitude (30 degree approach, 8 degree FOV) into a
 * 1024 x 1024 DEM of 0.07 m cells, registration of the same frame, and
 * hda_finish_dem. Prints `bench <name> <value> <unit>` lines; best of N runs.
 * Synthetic terrain: gentle sinusoids (analytic ranges by bisection).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>
#include <time.h>

#include "hda/hda.h"

static hda_ctx_t ctx;
static float rng[128 * 128];

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double terrain(double x, double y)
{
    return 0.6 * sin(0.5 * x) * cos(0.4 * y) + 0.3 * sin(1.3 * x + 0.7 * y);
}

/* Sensor at p looking at the origin, columns along +x. */
static hda_pose_t look_at(hda_vec3_t p)
{
    hda_vec3_t z = hda_v3_normalize(hda_v3_scale(p, -1.0));
    hda_vec3_t x = hda_v3_normalize(hda_v3_cross(hda_v3(0, 1, 0), z));
    hda_vec3_t y = hda_v3_cross(z, x);
    hda_mat3_t R;
    hda_pose_t pose;
    R.m[0][0] = x.x; R.m[0][1] = y.x; R.m[0][2] = z.x;
    R.m[1][0] = x.y; R.m[1][1] = y.y; R.m[1][2] = z.y;
    R.m[2][0] = x.z; R.m[2][1] = y.z; R.m[2][2] = z.z;
    pose.q = hda_m3_to_q(&R);
    pose.t = p;
    return pose;
}

static void render(const hda_config_t *c, const hda_pose_t *p)
{
    hda_mat3_t R = hda_q_to_m3(p->q);
    uint32_t u, v;
    for (v = 0; v < c->sensor.rows; v++) {
        for (u = 0; u < c->sensor.cols; u++) {
            hda_vec3_t d = hda_m3_apply(&R, hda_sensor_dir(&c->sensor, u, v));
            double lo = 10.0, hi = 3000.0;
            int it;
            for (it = 0; it < 60; it++) {
                double mid = 0.5 * (lo + hi);
                hda_vec3_t q = hda_v3_add(p->t, hda_v3_scale(d, mid));
                if (q.z > terrain(q.x, q.y)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            rng[v * c->sensor.cols + u] = (float)(0.5 * (lo + hi));
        }
    }
}

int main(int argc, char **argv)
{
    hda_config_t c;
    hda_frame_t f;
    hda_frame_result_t r;
    const int n_frames = (argc > 1) ? 4 : 40; /* any argument: short run (callgrind) */
    double best_bp = 1e9, best_reg = 1e9, t0, t1;
    int k, st;
    hda_config_default(&c);
    c.reg.enable = 0;
    if (hda_init(&ctx, &c) != HDA_OK) {
        return 1;
    }
    memset(&f, 0, sizeof f);
    f.cols = 128;
    f.rows = 128;
    f.range = rng;
    for (k = 0; k < n_frames; k++) {
        /* 30 degree approach at 500 m altitude, drifting 0.5 m per frame */
        hda_pose_t p = look_at(hda_v3(0.013 * k, -288.7 + 0.5 * k, 500.0 - 0.29 * k));
        render(&c, &p);
        f.number = (uint32_t)k + 1u;
        f.time_s = (double)k / 30.0;
        f.prior = p;
        ctx.cfg.reg.enable = (k >= 2) ? 1u : 0u;
        t0 = now_s();
        st = hda_push_frame(&ctx, &f, &r);
        t1 = now_s();
        if (st != HDA_OK) {
            fprintf(stderr, "push_frame: %s\n", hda_status_str(st));
            return 1;
        }
        if (k >= 2 && t1 - t0 < best_reg) {
            best_reg = t1 - t0;
        }
        if (k < 2 && t1 - t0 < best_bp) {
            best_bp = t1 - t0;
        }
    }
    /* back-projection alone: registration off */
    ctx.cfg.reg.enable = 0u;
    for (k = 0; k < (argc > 1 ? 1 : 10); k++) {
        f.number++;
        f.time_s += 0.033;
        t0 = now_s();
        st = hda_push_frame(&ctx, &f, &r);
        t1 = now_s();
        if (getenv("BENCH_VERBOSE")) fprintf(stderr, "bp %d st %d %.3f ms used %u\n", k, st, (t1 - t0) * 1e3, r.px_used);
        if (st == HDA_OK && t1 - t0 < best_bp) {
            best_bp = t1 - t0;
        }
    }
    printf("bench sr_backproject_128x128_500m_ms %.3f ms\n", best_bp * 1e3);
    printf("bench sr_cells_per_pixel %.1f cells\n", (double)r.cells_hit / (double)(r.px_used ? r.px_used : 1u));
    printf("bench reg_plus_backproject_128x128_ms %.3f ms\n", best_reg * 1e3);
    t0 = now_s();
    st = hda_finish_dem(&ctx);
    t1 = now_s();
    if (st != HDA_OK) {
        fprintf(stderr, "finish_dem: %s\n", hda_status_str(st));
        return 1;
    }
    printf("bench finish_dem_1024x1024_ms %.1f ms\n", (t1 - t0) * 1e3);
    printf("bench context_size_mib %.2f MiB\n", (double)sizeof(hda_ctx_t) / 1048576.0);
    return 0;
}
