/* Bench of hda_haa_run: 1024 x 1024 synthetic DEM at 0.07 m (gentle slope,
 * roughness, 300 box/dome rocks, a few holes), 3 m diameter footprint, step 1
 * and step 4. Prints "bench <name> <value> <unit>": best of RUNS runs, process
 * CPU time (CLOCK_PROCESS_CPUTIME_ID: robust on a shared, loaded machine). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <time.h>

#include "hda/hda_haa.h"
#include "hda/hda_status.h"

#define R 1024u
#define C 1024u
#define RUNS 5

static hda_haa_work_t work;
static float dem[R * C];
static uint16_t hits[R * C];
static uint8_t cls[R * C], safe[R * C];
static int runs = RUNS;

static uint32_t lcg = 12345u;
static double urand(void)
{
    lcg = lcg * 1664525u + 1013904223u;
    return (double)(lcg >> 8) / 16777216.0;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static void terrain(void)
{
    uint32_t i, j, k;
    for (i = 0; i < R; i++) {
        for (j = 0; j < C; j++) {
            double x = j * 0.07, y = i * 0.07;
            dem[i * C + j] = (float)(0.05 * x + 0.02 * y + 0.03 * sin(0.9 * x) * cos(1.3 * y) + 0.01 * (urand() - 0.5));
            hits[i * C + j] = (uint16_t)(1 + (urand() < 0.98 ? 3 : 0));
        }
    }
    for (k = 0; k < 300; k++) {
        int ci = (int)(urand() * R), cj = (int)(urand() * C);
        int rad = 2 + (int)(urand() * 8);
        double hgt = (k % 7 == 0) ? -0.5 : 0.2 + 0.4 * urand();
        int di, dj;
        for (di = -rad; di <= rad; di++) {
            for (dj = -rad; dj <= rad; dj++) {
                int ii = ci + di, jj = cj + dj;
                if (ii >= 0 && jj >= 0 && ii < (int)R && jj < (int)C && di * di + dj * dj <= rad * rad) {
                    dem[ii * (int)C + jj] += (float)hgt;
                }
            }
        }
    }
}

static double run(uint32_t step, hda_haa_result_t *res)
{
    hda_grid_t g = {-35.84, -35.84, 0.07, R, C};
    hda_haa_params_t p;
    double best = 1e30;
    int r;
    hda_haa_params_default(&p);
    p.step = step;
    p.n_sites = 8;
    for (r = 0; r < runs; r++) {
        double t0 = now_ms(), t;
        int st = hda_haa_run(&work, &g, dem, hits, &p, cls, safe, res);
        t = now_ms() - t0;
        if (st != HDA_OK) {
            fprintf(stderr, "hda_haa_run: %s\n", hda_status_str(st));
            return -1.0;
        }
        if (t < best) {
            best = t;
        }
    }
    return best;
}

/* Separate functions so that callgrind (scripts/bench-instr.sh) counts each step. */
#if defined(__GNUC__)
#define BENCH_NOINLINE __attribute__((noinline))
#else
#define BENCH_NOINLINE
#endif
BENCH_NOINLINE static double run_step1(hda_haa_result_t *res)
{
    return run(1u, res);
}
BENCH_NOINLINE static double run_step4(hda_haa_result_t *res)
{
    return run(4u, res);
}

int main(int argc, char **argv)
{
    hda_haa_result_t res;
    double t1, t4;
    (void)argv;
    if (argc > 1) {
        runs = 1;
    }
    terrain();
    t1 = run_step1(&res);
    fprintf(stderr, "step1: evaluated %u safe %u candidates %u sites %u rock %u hole %u slope %u\n", res.n_evaluated,
            res.n_safe, res.n_candidates, res.n_sites, res.n_rock, res.n_hole, res.n_slope);
    t4 = run_step4(&res);
    fprintf(stderr, "step4: evaluated %u safe %u candidates %u sites %u\n", res.n_evaluated, res.n_safe,
            res.n_candidates, res.n_sites);
    if (t1 < 0.0 || t4 < 0.0) {
        return 1;
    }
    printf("bench haa_step1_1024_ms %.2f ms\n", t1);
    printf("bench haa_step4_1024_ms %.2f ms\n", t4);
    printf("bench haa_work_mib %.2f MiB\n", (double)sizeof work / 1048576.0);
    return 0;
}
