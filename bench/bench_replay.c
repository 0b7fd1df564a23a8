/*
 * Replay of a recorded scenario through the flight library: hda_init with the
 * recorded configuration, hda_push_frame of every recorded frame, hda_finish_dem,
 * hda_run_haa with the recorded flight HAA parameters (vehicle pose: the pose of
 * the last push_frame result, as sil/run.py passes it). The recording
 * (`python -m sil record`, format in sil/record.py and docs/performance.md) holds
 * exactly what `python -m sil run --link inproc` gives the library.
 *
 *   bench_replay [--instr] [--parts N] [--frames N] [--passes P] [--suffix S] [--csv FILE] FILE.hdarec
 *
 * Default: process CPU time of each call (CLOCK_PROCESS_CPUTIME_ID). The whole map is
 * replayed P times (default 2; hda_reset between passes, which must end on the same
 * pose), and each frame's time is its best over the passes: the first pass alone pays
 * the first touch of the context's pages. Printed as
 *   bench push_frame_ms_mean|p99|max<S> <ms> ms (over the frames' best times),
 *   bench finish_dem_ms<S> (best of the passes), bench run_haa_ms<S> (best of 3 runs on
 *   the last finished DEM), bench ctx_bytes<S>;
 * p99 is the nearest-rank 99th percentile (the ceil(0.99 n)-th smallest).
 * --instr: for callgrind (`--collect-atstart=no`): collection is switched on
 * around each library call only, and each call's counts are dumped on their own
 * ("push_frame <k>", "finish_dem", "run_haa"); scripts/bench-instr.sh reads the
 * dumps. --csv: per-frame CPU times and registered poses
 * (frame,number,push_frame_ms,status,tx,ty,tz,qw,qx,qy,qz; %.17g). Any bad or
 * truncated file: a message on stderr and exit status 2.
 * --parts N: each frame split over N parts (hda_push_begin / hda_push_work / hda_push_end). With
 * --instr the parts run one after another in this thread and each call is dumped on its own
 * ("push_begin <k>", "push_work <k> <round> <part>", "push_step <k> <round>", "push_end <k>";
 * cg_calls.py takes the critical path: begin + the slowest part of each round + the steps + end). Without it they run on N POSIX
 * threads (fsw/src/port/posix/parts.c) and the times are wall-clock (CLOCK_MONOTONIC), as the
 * process CPU time would add the threads up. The DEM finish is split the same way
 * (hda_finish_begin / work / step / end; with --instr "finish_begin", "finish_work <round> <part>",
 * "finish_step <round>", "finish_end"; without it hda_parts_finish on the threads). On stderr the
 * fingerprints (FNV-1a) of the finished map (dem_raw, dem, PSF, rock gain) and of the HAA products
 * (class and safe maps, result) compare builds and part counts.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* callgrind client requests (Debian valgrind ships the header); without it --instr is refused */
#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define HAVE_CALLGRIND 1
#endif
#endif
#ifndef HAVE_CALLGRIND
#define HAVE_CALLGRIND 0
#define CALLGRIND_ZERO_STATS
#define CALLGRIND_TOGGLE_COLLECT
#define CALLGRIND_DUMP_STATS_AT(s) ((void)(s))
#endif

#include "hda/hda.h"
#include "port/posix/parts.h"

#define REC_VERSION 1u
#define HDR_BYTES 48u
#define FRAME_HDR_BYTES 68u

static const unsigned char rec_magic[8] = {'H', 'D', 'A', 'R', 'E', 'C', 0, 1};
static const unsigned char end_magic[8] = {'H', 'D', 'A', 'E', 'N', 'D', 0, 1};

static hda_ctx_t ctx;

static const char *path;

static void die(const char *what)
{
    fprintf(stderr, "bench_replay: %s: %s\n", path ? path : "?", what);
    exit(2);
}

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static double f64(const unsigned char *p)
{
    double d;
    memcpy(&d, p, sizeof d); /* host is little-endian (checked in main) */
    return d;
}

static clockid_t clock_id = CLOCK_PROCESS_CPUTIME_ID;

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(clock_id, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* One frame split over nparts parts, one part after another, each call dumped on its own. */
static int push_parts_instr(hda_ctx_t *c, const hda_frame_t *frame, uint32_t k, uint32_t nparts,
                            hda_frame_result_t *res)
{
    char label[64];
    uint32_t round, p;
    int st;
    CALLGRIND_ZERO_STATS;
    CALLGRIND_TOGGLE_COLLECT;
    st = hda_push_begin(c, frame, nparts, res);
    CALLGRIND_TOGGLE_COLLECT;
    snprintf(label, sizeof label, "push_begin %u", (unsigned)k);
    CALLGRIND_DUMP_STATS_AT(label);
    if (st != HDA_OK) {
        return st;
    }
    for (round = 0; round < (uint32_t)HDA_PUSH_MAX_STEPS; round++) {
        for (p = 0; p < nparts; p++) {
            CALLGRIND_ZERO_STATS;
            CALLGRIND_TOGGLE_COLLECT;
            st = hda_push_work(c, p, nparts);
            CALLGRIND_TOGGLE_COLLECT;
            snprintf(label, sizeof label, "push_work %u %u %u", (unsigned)k, (unsigned)round, (unsigned)p);
            CALLGRIND_DUMP_STATS_AT(label);
            if (st != HDA_OK) {
                return st;
            }
        }
        CALLGRIND_ZERO_STATS;
        CALLGRIND_TOGGLE_COLLECT;
        st = hda_push_step(c);
        CALLGRIND_TOGGLE_COLLECT;
        snprintf(label, sizeof label, "push_step %u %u", (unsigned)k, (unsigned)round);
        CALLGRIND_DUMP_STATS_AT(label);
        if (st != HDA_PUSH_MORE) {
            break;
        }
    }
    if (st != HDA_OK) {
        return st;
    }
    CALLGRIND_ZERO_STATS;
    CALLGRIND_TOGGLE_COLLECT;
    st = hda_push_end(c, res);
    CALLGRIND_TOGGLE_COLLECT;
    snprintf(label, sizeof label, "push_end %u", (unsigned)k);
    CALLGRIND_DUMP_STATS_AT(label);
    return st;
}

/* The DEM finish split over nparts parts, one part after another, each call dumped on its own
 * ("finish_begin", "finish_work <round> <part>", "finish_step <round>", "finish_end"). */
static int finish_parts_instr(hda_ctx_t *c, uint32_t nparts)
{
    char label[64];
    uint32_t round, p;
    int st;
    CALLGRIND_ZERO_STATS;
    CALLGRIND_TOGGLE_COLLECT;
    st = hda_finish_begin(c, nparts);
    CALLGRIND_TOGGLE_COLLECT;
    CALLGRIND_DUMP_STATS_AT("finish_begin");
    if (st != HDA_OK) {
        return st;
    }
    for (round = 0; round < (uint32_t)HDA_FINISH_MAX_STEPS; round++) {
        for (p = 0; p < nparts; p++) {
            CALLGRIND_ZERO_STATS;
            CALLGRIND_TOGGLE_COLLECT;
            st = hda_finish_work(c, p, nparts);
            CALLGRIND_TOGGLE_COLLECT;
            snprintf(label, sizeof label, "finish_work %u %u", (unsigned)round, (unsigned)p);
            CALLGRIND_DUMP_STATS_AT(label);
            if (st != HDA_OK) {
                return st;
            }
        }
        CALLGRIND_ZERO_STATS;
        CALLGRIND_TOGGLE_COLLECT;
        st = hda_finish_step(c);
        CALLGRIND_TOGGLE_COLLECT;
        snprintf(label, sizeof label, "finish_step %u", (unsigned)round);
        CALLGRIND_DUMP_STATS_AT(label);
        if (st != HDA_PUSH_MORE) {
            break;
        }
    }
    if (st != HDA_OK) {
        return st;
    }
    CALLGRIND_ZERO_STATS;
    CALLGRIND_TOGGLE_COLLECT;
    st = hda_finish_end(c);
    CALLGRIND_TOGGLE_COLLECT;
    CALLGRIND_DUMP_STATS_AT("finish_end");
    return st;
}

/* FNV-1a over n bytes, continuing h: a fingerprint of the products (stderr) to compare builds. */
static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = (const unsigned char *)p;
    size_t k;
    for (k = 0; k < n; k++) {
        h = (h ^ b[k]) * 1099511628211ull;
    }
    return h;
}

static void xread(FILE *f, void *buf, size_t n, const char *what)
{
    if (fread(buf, 1, n, f) != n) {
        char msg[160];
        snprintf(msg, sizeof msg, "truncated file (reading %s)", what);
        die(msg);
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    int instr = 0, i, st, pass, passes = 2;
    uint32_t nparts = 1u;
    hda_parts_pool_t pool;
    long data_off;
    hda_pose_t prev_pose;
    long max_frames = -1;
    const char *suffix = "", *csv_path = NULL;
    unsigned char hdr[HDR_BYTES], fh[FRAME_HDR_BYTES], tail[8];
    uint32_t n_rec, n, cols, rows, npx, k, cfg_sz, haa_sz;
    hda_config_t cfg;
    hda_haa_params_t hp;
    hda_haa_result_t hres;
    hda_frame_t fr;
    hda_frame_result_t res;
    float *rng;
    uint8_t *flags;
    double *ms, *sorted, sum = 0.0, t0, t_finish = 0.0, t_haa = 1e30;
    uint32_t n_nodata = 0, kmax = 0;
    FILE *f, *csv = NULL;
    const uint16_t one = 1u;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--instr") == 0) {
            instr = 1;
        } else if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
            max_frames = strtol(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--parts") == 0 && i + 1 < argc) {
            const int np = atoi(argv[++i]);
            if (np < 1 || np > HDA_MAX_PARTS) {
                fprintf(stderr, "bench_replay: --parts 1..%d\n", HDA_MAX_PARTS);
                return 2;
            }
            nparts = (uint32_t)np;
        } else if (strcmp(argv[i], "--passes") == 0 && i + 1 < argc) {
            passes = atoi(argv[++i]);
            if (passes < 1 || passes > 100) {
                fprintf(stderr, "bench_replay: --passes 1..100\n");
                return 2;
            }
        } else if (strcmp(argv[i], "--suffix") == 0 && i + 1 < argc) {
            suffix = argv[++i];
        } else if (strcmp(argv[i], "--csv") == 0 && i + 1 < argc) {
            csv_path = argv[++i];
        } else if (argv[i][0] == '-' || path != NULL) {
            fprintf(stderr, "usage: bench_replay [--instr] [--parts N] [--frames N] [--passes P] [--suffix S] [--csv FILE] FILE.hdarec\n");
            return 2;
        } else {
            path = argv[i];
        }
    }
    if (instr) {
        passes = 1;
    }
    if (instr && !HAVE_CALLGRIND) {
        fprintf(stderr, "bench_replay: built without <valgrind/callgrind.h>: --instr unavailable\n");
        return 2;
    }
    if (path == NULL) {
        fprintf(stderr, "usage: bench_replay [--instr] [--parts N] [--frames N] [--passes P] [--suffix S] [--csv FILE] FILE.hdarec\n");
        return 2;
    }
    if (*(const unsigned char *)&one != 1u) {
        die("the recording's struct blobs are little-endian host bytes: replay on a little-endian host");
    }
    f = fopen(path, "rb");
    if (f == NULL) {
        die("cannot open");
    }
    xread(f, hdr, sizeof hdr, "header");
    if (memcmp(hdr, rec_magic, 8) != 0) {
        die("bad magic (not an hda recording: python -m sil record)");
    }
    if (le32(hdr + 8) != REC_VERSION) {
        die("unsupported recording version");
    }
    cfg_sz = le32(hdr + 12);
    haa_sz = le32(hdr + 16);
    n_rec = le32(hdr + 20);
    cols = le32(hdr + 24);
    rows = le32(hdr + 28);
    if (cfg_sz != sizeof cfg || haa_sz != sizeof hp) {
        die("config or HAA parameter size differs from this library's (recorded by another version: record again)");
    }
    if (n_rec == 0u || cols == 0u || rows == 0u || cols > 4096u || rows > 4096u) {
        die("bad frame count or size in the header");
    }
    xread(f, &cfg, sizeof cfg, "config");
    xread(f, &hp, sizeof hp, "HAA parameters");
    n = (max_frames > 0 && (unsigned long)max_frames < n_rec) ? (uint32_t)max_frames : n_rec;
    npx = cols * rows;
    rng = malloc(sizeof *rng * npx);
    flags = malloc(npx);
    ms = calloc(n, sizeof *ms);
    sorted = calloc(n, sizeof *sorted);
    if (rng == NULL || flags == NULL || ms == NULL || sorted == NULL) {
        die("out of memory");
    }
    st = hda_init(&ctx, &cfg);
    if (st != HDA_OK) {
        fprintf(stderr, "bench_replay: hda_init: %s\n", hda_status_str(st));
        return 1;
    }
    if (csv_path != NULL && !instr) {
        csv = fopen(csv_path, "w");
        if (csv == NULL) {
            die("cannot write the CSV file");
        }
        fprintf(csv, "frame,number,push_frame_ms,status,tx,ty,tz,qw,qx,qy,qz\n");
    }
    data_off = ftell(f);
    if (nparts > 1u && !instr) {
        clock_id = CLOCK_MONOTONIC;
        st = hda_parts_start(&pool, &ctx, nparts);
        if (st != HDA_OK) {
            fprintf(stderr, "bench_replay: hda_parts_start: %s\n", hda_status_str(st));
            return 1;
        }
    }
    for (pass = 0; pass < passes; pass++) {
        if (pass > 0) { /* the same map again from an empty context: steady-state (warm) timings */
            prev_pose = res.pose;
            if (data_off < 0 || fseek(f, data_off, SEEK_SET) != 0) {
                die("cannot seek back to the first frame");
            }
            st = hda_reset(&ctx);
            if (st != HDA_OK) {
                fprintf(stderr, "bench_replay: hda_reset: %s\n", hda_status_str(st));
                return 1;
            }
        }
        memset(&res, 0, sizeof res);
        n_nodata = 0;
        for (k = 0; k < n; k++) {
            char label[48];
            xread(f, fh, sizeof fh, "frame header");
            xread(f, rng, sizeof *rng * npx, "frame ranges");
            xread(f, flags, npx, "frame flags");
            memset(&fr, 0, sizeof fr);
            fr.number = le32(fh);
            fr.time_s = f64(fh + 4);
            fr.prior.t.x = f64(fh + 12);
            fr.prior.t.y = f64(fh + 20);
            fr.prior.t.z = f64(fh + 28);
            fr.prior.q.w = f64(fh + 36);
            fr.prior.q.x = f64(fh + 44);
            fr.prior.q.y = f64(fh + 52);
            fr.prior.q.z = f64(fh + 60);
            fr.cols = cols;
            fr.rows = rows;
            fr.range = rng;
            fr.flags = flags;
            if (instr && nparts > 1u) {
                st = push_parts_instr(&ctx, &fr, k, nparts, &res);
            } else if (instr) {
                CALLGRIND_ZERO_STATS;
                CALLGRIND_TOGGLE_COLLECT;
                st = hda_push_frame(&ctx, &fr, &res);
                CALLGRIND_TOGGLE_COLLECT;
                snprintf(label, sizeof label, "push_frame %u", (unsigned)k);
                CALLGRIND_DUMP_STATS_AT(label);
            } else {
                t0 = cpu_ms();
                st = (nparts > 1u) ? hda_parts_push(&pool, &fr, &res) : hda_push_frame(&ctx, &fr, &res);
                t0 = cpu_ms() - t0;
                if (pass == 0 || t0 < ms[k]) {
                    ms[k] = t0;
                }
            }
            if (st == HDA_ERR_NO_DATA) {
                n_nodata++; /* accepted as sil/fswlib.py does: the frame adds nothing */
            } else if (st != HDA_OK) {
                fprintf(stderr, "bench_replay: push_frame %u (number %u): %s\n", (unsigned)k, (unsigned)fr.number,
                        hda_status_str(st));
                return 1;
            }
            if (csv != NULL && pass == passes - 1) {
                fprintf(csv, "%u,%u,%.4f,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", (unsigned)k,
                        (unsigned)fr.number, ms[k], st, res.pose.t.x, res.pose.t.y, res.pose.t.z, res.pose.q.w,
                        res.pose.q.x, res.pose.q.y, res.pose.q.z);
            }
        }
        if (n == n_rec) {
            xread(f, tail, sizeof tail, "end magic");
            if (memcmp(tail, end_magic, 8) != 0 || fgetc(f) != EOF) {
                die("bad end of file (corrupt recording)");
            }
        }
        if (pass > 0 && memcmp(&prev_pose, &res.pose, sizeof prev_pose) != 0) {
            fprintf(stderr, "bench_replay: pass %d ended on another pose than pass 1 (not deterministic)\n", pass + 1);
            return 1;
        }
        if (instr && nparts > 1u) {
            st = finish_parts_instr(&ctx, nparts);
        } else if (instr) {
            CALLGRIND_ZERO_STATS;
            CALLGRIND_TOGGLE_COLLECT;
            st = hda_finish_dem(&ctx);
            CALLGRIND_TOGGLE_COLLECT;
            CALLGRIND_DUMP_STATS_AT("finish_dem");
        } else {
            t0 = cpu_ms();
            st = (nparts > 1u) ? hda_parts_finish(&pool) : hda_finish_dem(&ctx);
            t0 = cpu_ms() - t0;
            if (pass == 0 || t0 < t_finish) {
                t_finish = t0;
            }
        }
        if (st != HDA_OK) {
            fprintf(stderr, "bench_replay: finish_dem: %s\n", hda_status_str(st));
            return 1;
        }
    }
    fclose(f);
    if (nparts > 1u && !instr) {
        hda_parts_stop(&pool);
    }
    if (csv != NULL) {
        fclose(csv);
    }
    for (k = 0; k < n; k++) {
        if (ms[k] > ms[kmax]) {
            kmax = k;
        }
        sum += ms[k];
    }
    /* the HAA parameters' vehicle pose: the last registered pose (sil/run.py) */
    hp.vehicle_pos = res.pose.t;
    hp.vehicle_att = res.pose.q;
    for (i = 0; i < (instr ? 1 : 3); i++) {
        if (instr) {
            CALLGRIND_ZERO_STATS;
            CALLGRIND_TOGGLE_COLLECT;
            st = hda_run_haa(&ctx, &hp, &hres);
            CALLGRIND_TOGGLE_COLLECT;
            CALLGRIND_DUMP_STATS_AT("run_haa");
        } else {
            t0 = cpu_ms();
            st = hda_run_haa(&ctx, &hp, &hres);
            t0 = cpu_ms() - t0;
            if (t0 < t_haa) {
                t_haa = t0;
            }
        }
        if (st != HDA_OK) {
            fprintf(stderr, "bench_replay: run_haa: %s\n", hda_status_str(st));
            return 1;
        }
    }
    fprintf(stderr, "bench_replay: %s: %u of %u frames (%u without data), last pose %.6f %.6f %.6f, %u sites, "
            "best (%.3f, %.3f)\n", path, (unsigned)n, (unsigned)n_rec, (unsigned)n_nodata, res.pose.t.x,
            res.pose.t.y, res.pose.t.z, (unsigned)hres.n_sites, hres.n_sites ? hres.sites[0].x : 0.0,
            hres.n_sites ? hres.sites[0].y : 0.0);
    {
        /* fingerprints of the finished map and the HAA products (compare builds and part counts) */
        const size_t nc = (size_t)ctx.cfg.grid.rows * ctx.cfg.grid.cols;
        uint64_t hd = 14695981039346656037ull, hh = 14695981039346656037ull;
        hd = fnv(hd, ctx.sr.dem_raw, nc * sizeof ctx.sr.dem_raw[0]);
        hd = fnv(hd, ctx.sr.dem, nc * sizeof ctx.sr.dem[0]);
        hd = fnv(hd, ctx.sr.psf, sizeof ctx.sr.psf);
        hd = fnv(hd, &ctx.sr.rock_gain, sizeof ctx.sr.rock_gain);
        hh = fnv(hh, ctx.class_map, nc);
        hh = fnv(hh, ctx.safe_map, nc);
        hh = fnv(hh, &ctx.haa_result, sizeof ctx.haa_result);
        fprintf(stderr, "bench_replay: fingerprints: finish %016llx, haa %016llx\n", (unsigned long long)hd,
                (unsigned long long)hh);
    }
    if (!instr) {
        size_t p99;
        memcpy(sorted, ms, sizeof *ms * n);
        qsort(sorted, n, sizeof *sorted, cmp_double);
        p99 = (size_t)((99u * n + 99u) / 100u); /* ceil(0.99 n), 1-based */
        printf("bench push_frame_ms_mean%s %.3f ms\n", suffix, sum / (double)n);
        printf("bench push_frame_ms_p99%s %.3f ms\n", suffix, sorted[p99 - 1u]);
        printf("bench push_frame_ms_max%s %.3f ms\n", suffix, ms[kmax]);
        fprintf(stderr, "bench_replay: slowest push_frame: frame %u\n", (unsigned)kmax);
        printf("bench finish_dem_ms%s %.1f ms\n", suffix, t_finish);
        printf("bench run_haa_ms%s %.1f ms\n", suffix, t_haa);
    }
    printf("bench ctx_bytes%s %lu B\n", suffix, (unsigned long)sizeof ctx);
    free(rng);
    free(flags);
    free(ms);
    free(sorted);
    return 0;
}
