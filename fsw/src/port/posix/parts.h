/* POSIX threads driver of a frame split over parts (hda_push_begin / hda_push_work / hda_push_step / hda_push_end)
 * and of the DEM finish split over parts (hda_finish_begin / work / step / end):
 * n - 1 worker threads and the calling thread each take one part; barriers between the stages. The
 * flight library owns no thread; this port does. docs/algorithms.md, Parts. */
#ifndef HDA_PORT_POSIX_PARTS_H
#define HDA_PORT_POSIX_PARTS_H

#include <pthread.h>
#include "hda/hda.h"

typedef struct hda_parts_pool hda_parts_pool_t;

/** The rounds a pool runs (hda_parts_pool_t.job). */
enum { HDA_PARTS_JOB_PUSH = 0, HDA_PARTS_JOB_FINISH = 1 };

/** One worker's view of the pool. */
typedef struct hda_parts_worker {
    hda_parts_pool_t *pool;
    uint32_t part;
} hda_parts_worker_t;

struct hda_parts_pool {
    hda_ctx_t *ctx;
    uint32_t n;                     /* parts, the caller included */
    int quit;                       /* set by hda_parts_stop before the start barrier */
    int more;                       /* set by the caller between a round's two barriers */
    int failed;                     /* a worker's hda_push_work / hda_finish_work returned an error */
    int job;                        /* the rounds the workers run: HDA_PARTS_JOB_* (set before the start barrier) */
    int ready;                      /* 0: starting, 1: run, -1: the start failed */
    pthread_mutex_t mx;             /* guards ready */
    pthread_cond_t cv;
    pthread_barrier_t bar;
    pthread_t th[HDA_MAX_PARTS];
    hda_parts_worker_t w[HDA_MAX_PARTS];
};

/** Start n - 1 workers for ctx (n in 1 .. HDA_MAX_PARTS): HDA_OK, HDA_ERR_PART, or HDA_ERR_IO when a
 *  thread or the barrier cannot be made (nothing is left running then). */
int hda_parts_start(hda_parts_pool_t *pool, hda_ctx_t *ctx, uint32_t n);

/** hda_push_frame over the pool's n parts: the same status, result and map as hda_push_frame. */
int hda_parts_push(hda_parts_pool_t *pool, const hda_frame_t *frame, hda_frame_result_t *res);

/** hda_finish_dem over the pool's n parts: the same status and map as hda_finish_dem. */
int hda_parts_finish(hda_parts_pool_t *pool);

/** Stop and join the workers. */
void hda_parts_stop(hda_parts_pool_t *pool);

#endif
