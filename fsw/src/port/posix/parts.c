/* POSIX threads driver of a frame split over parts (parts.h). Each frame: the caller runs
 * hda_push_begin; every thread passes the start barrier; then each round: every thread runs its part
 * (hda_push_work) and passes a barrier, the caller runs hda_push_step and sets `more`, and every
 * thread passes a second barrier and reads it. The caller runs hda_push_end. A frame that
 * hda_push_begin refuses never reaches the workers. The DEM finish runs the same way
 * (hda_finish_begin / work / step / end), the caller setting `job` before the start barrier. */
#define _POSIX_C_SOURCE 200809L
#include "port/posix/parts.h"

#include <string.h>

static void wait_all(hda_parts_pool_t *pool)
{
    (void)pthread_barrier_wait(&pool->bar);
}

static uint32_t rounds_max(int job)
{
    return (job == HDA_PARTS_JOB_FINISH) ? (uint32_t)HDA_FINISH_MAX_STEPS : (uint32_t)HDA_PUSH_MAX_STEPS;
}

static int work(hda_ctx_t *ctx, int job, uint32_t part, uint32_t n)
{
    return (job == HDA_PARTS_JOB_FINISH) ? hda_finish_work(ctx, part, n) : hda_push_work(ctx, part, n);
}

static int step(hda_ctx_t *ctx, int job)
{
    return (job == HDA_PARTS_JOB_FINISH) ? hda_finish_step(ctx) : hda_push_step(ctx);
}

/* The rounds of an opened job, the caller taking part 0: HDA_OK once the steps are over. */
static int run_rounds(hda_parts_pool_t *pool, int job)
{
    const uint32_t max = rounds_max(job);
    uint32_t round;
    int st = HDA_PUSH_MORE;
    pool->job = job;
    if (pool->n > 1u) {
        wait_all(pool);
    }
    for (round = 0; round < max; round++) {
        if (work(pool->ctx, job, 0u, pool->n) != HDA_OK) {
            pool->failed = 1;
        }
        if (pool->n > 1u) {
            wait_all(pool);
        }
        st = step(pool->ctx, job);
        /* the last round stops the workers too: more is 0 once the steps are over (or failed) */
        pool->more = (st == HDA_PUSH_MORE && round + 1u < max) ? 1 : 0;
        if (pool->n > 1u) {
            wait_all(pool);
        }
        if (!pool->more) {
            break;
        }
    }
    return (st == HDA_PUSH_MORE) ? HDA_ERR_PART : st; /* not reached: the rounds end within their bound */
}

static void *worker(void *arg)
{
    hda_parts_worker_t *w = (hda_parts_worker_t *)arg;
    hda_parts_pool_t *pool = w->pool;
    int ready;
    (void)pthread_mutex_lock(&pool->mx);
    while (pool->ready == 0) {
        (void)pthread_cond_wait(&pool->cv, &pool->mx);
    }
    ready = pool->ready;
    (void)pthread_mutex_unlock(&pool->mx);
    if (ready < 0) {
        return NULL; /* another worker could not be started */
    }
    for (;;) {
        uint32_t round;
        wait_all(pool); /* the start of a frame, or the stop */
        if (pool->quit) {
            return NULL;
        }
        for (round = 0; round < rounds_max(pool->job); round++) {
            if (work(pool->ctx, pool->job, w->part, pool->n) != HDA_OK) {
                pool->failed = 1; /* not reached: the caller opened the rounds for n parts */
            }
            wait_all(pool); /* every part's share done */
            wait_all(pool); /* the caller's step done: more is set */
            if (!pool->more) {
                break;
            }
        }
    }
}

/* Release the workers made so far: 1 to run, -1 to end. */
static void release(hda_parts_pool_t *pool, int ready)
{
    (void)pthread_mutex_lock(&pool->mx);
    pool->ready = ready;
    (void)pthread_cond_broadcast(&pool->cv);
    (void)pthread_mutex_unlock(&pool->mx);
}

int hda_parts_start(hda_parts_pool_t *pool, hda_ctx_t *ctx, uint32_t n)
{
    uint32_t p, q;
    if (pool == NULL || ctx == NULL) {
        return HDA_ERR_NULL;
    }
    if (n < 1u || n > (uint32_t)HDA_MAX_PARTS) {
        return HDA_ERR_PART;
    }
    memset(pool, 0, sizeof *pool);
    pool->n = n;
    if (pthread_mutex_init(&pool->mx, NULL) != 0) {
        return HDA_ERR_IO;
    }
    if (pthread_cond_init(&pool->cv, NULL) != 0) {
        (void)pthread_mutex_destroy(&pool->mx);
        return HDA_ERR_IO;
    }
    if (pthread_barrier_init(&pool->bar, NULL, n) != 0) {
        (void)pthread_cond_destroy(&pool->cv);
        (void)pthread_mutex_destroy(&pool->mx);
        return HDA_ERR_IO;
    }
    for (p = 1; p < n; p++) {
        pool->w[p].pool = pool;
        pool->w[p].part = p;
        if (pthread_create(&pool->th[p], NULL, worker, &pool->w[p]) != 0) {
            release(pool, -1);
            for (q = 1; q < p; q++) {
                (void)pthread_join(pool->th[q], NULL);
            }
            (void)pthread_barrier_destroy(&pool->bar);
            (void)pthread_cond_destroy(&pool->cv);
            (void)pthread_mutex_destroy(&pool->mx);
            return HDA_ERR_IO;
        }
    }
    pool->ctx = ctx;
    release(pool, 1);
    return HDA_OK;
}

int hda_parts_push(hda_parts_pool_t *pool, const hda_frame_t *frame, hda_frame_result_t *res)
{
    int st;
    if (pool == NULL || pool->ctx == NULL) {
        return HDA_ERR_NULL;
    }
    st = hda_push_begin(pool->ctx, frame, pool->n, res);
    if (st != HDA_OK) {
        return st;
    }
    st = run_rounds(pool, HDA_PARTS_JOB_PUSH);
    if (st != HDA_OK) {
        return st;
    }
    st = hda_push_end(pool->ctx, res);
    return (pool->failed && st == HDA_OK) ? HDA_ERR_PART : st;
}

int hda_parts_finish(hda_parts_pool_t *pool)
{
    int st;
    if (pool == NULL || pool->ctx == NULL) {
        return HDA_ERR_NULL;
    }
    st = hda_finish_begin(pool->ctx, pool->n);
    if (st != HDA_OK) {
        return st;
    }
    st = run_rounds(pool, HDA_PARTS_JOB_FINISH);
    if (st != HDA_OK) {
        return st;
    }
    st = hda_finish_end(pool->ctx);
    return (pool->failed && st == HDA_OK) ? HDA_ERR_PART : st;
}

void hda_parts_stop(hda_parts_pool_t *pool)
{
    uint32_t p;
    if (pool == NULL || pool->ctx == NULL) {
        return;
    }
    if (pool->n > 1u) {
        pool->quit = 1;
        wait_all(pool);
        for (p = 1; p < pool->n; p++) {
            (void)pthread_join(pool->th[p], NULL);
        }
    }
    (void)pthread_barrier_destroy(&pool->bar);
    (void)pthread_cond_destroy(&pool->cv);
    (void)pthread_mutex_destroy(&pool->mx);
    pool->ctx = NULL;
}
