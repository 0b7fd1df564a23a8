/* hda_fsw application: link deframing, command dispatch, telemetry.
 *
 * Structure (docs/architecture.md, The flight application):
 *   - the link: one link_ops_t per link (serial COBS, CAN SLCAN + ISO-TP),
 *     chosen once at init; nothing else branches on the link;
 *   - the packet checks (space packet, APID, length rule) and one command
 *     table {apid, length rule, downlink policy, handler};
 *   - every handler returns its answer; the dispatcher sends exactly one ACK
 *     or REJECT per telecommand (a MAP_REQUEST for all tiles defers its ACK
 *     to the downlink state machine, which sends it exactly once);
 *   - FRAME and LOAD_DEM row blocks go through one assembler (link/rowasm.h);
 *   - one downlink state machine (dl_*), with the mid-download policy of
 *     docs/icd.md section 4.5. */
#include <math.h>
#include <string.h>

#include "app/fsw.h"
#include "hda/hda_status.h"
#include "link/can.h"
#include "link/cobs.h"
#include "link/isotp.h"
#include "link/rowasm.h"
#include "link/slcan.h"
#include "link/spp.h"
#include "link/txq.h"
#include "link/wire.h"

#define NO_HDR 0xFFFFu
#define TILE_HDR HDA_MSG_MAP_TILE_HDR_LEN

/* ------------------------------------------------------------ types */
/** One link: deframing in, telemetry out. */
typedef struct link_ops {
    void (*rx_byte)(uint8_t b);                 /**< one byte read from the line */
    void (*poll)(void);                         /**< line and transport timeouts, queued telemetry */
    int (*send)(const uint8_t *pkt, size_t n);  /**< one telemetry packet: HDA_OK, or negative (lost) */
    int (*room)(size_t n);                      /**< 1 when n bytes of telemetry can go now without loss */
    int (*busy)(void);                          /**< 1 while telemetry is queued or in transfer */
} link_ops_t;

/** A telecommand that passed the packet checks. */
typedef struct tc {
    uint16_t apid, seq;
    const uint8_t *body;
    size_t len;
} tc_t;

/** What a handler answers: one ACK, one REJECT, or (MAP_REQUEST for all tiles) later. */
typedef enum { ANS_ACK = 0, ANS_REJECT = 1, ANS_DEFERRED = 2 } ans_kind_t;
typedef struct answer {
    ans_kind_t kind;
    int status; /**< ACK status or REJECT reason */
    uint32_t info;
} answer_t;

/** Length rule of a command body. */
typedef enum { LEN_EXACT = 0, LEN_MIN = 1 } len_rule_t;

/** What a command does to a running map download (docs/icd.md 4.5). */
typedef enum {
    DLP_SERVE = 0, /**< served beside the download (STATUS_REQUEST) */
    DLP_BUSY = 1,  /**< refused while a download runs: ACK HDA_ERR_BUSY (MAP_REQUEST) */
    DLP_ABORT = 2  /**< ends the download first (its ACK: HDA_ERR_ABORTED), then executes */
} dl_policy_t;

typedef struct cmd {
    uint16_t apid;
    uint8_t len_rule;  /**< len_rule_t */
    uint8_t dl_policy; /**< dl_policy_t */
    uint32_t len;      /**< exact or minimum body length */
    answer_t (*fn)(const tc_t *tc);
} cmd_t;

/** Tiling of one map download. */
typedef struct dl_plan {
    uint8_t map;
    uint16_t rows_per_tile;
    uint16_t n_tiles;
} dl_plan_t;

typedef enum { DL_IDLE = 0, DL_STREAM = 1 } dl_state_t;

typedef struct downlink {
    uint8_t state; /**< dl_state_t */
    dl_plan_t plan;
    uint16_t next; /**< tiles sent */
    uint16_t apid, seq;
} downlink_t;

typedef struct fsw {
    hda_fsw_cfg_t cfg;
    const link_ops_t *link;
    hda_fsw_out_fn out;
    void *user;
    uint32_t now_ms, start_ms, last_rx_ms;
    uint32_t cnt[HDA_CNT_N];
    int32_t last_error;
    uint16_t last_error_apid;
    uint16_t tm_seq;
    uint16_t tc_seq_next;
    uint8_t have_tc_seq;
    uint8_t shutdown;
    /* frame plausibility: the refused frames that may resynchronise a one-frame map */
    uint32_t resync_n;
    uint32_t resync_number;
    double resync_time_s;
    /* serial link */
    hda_cobs_dec_t cobs;
    uint8_t cobs_buf[HDA_SPP_MAX_PACKET];
    uint8_t enc[HDA_COBS_MAX_ENCODED(HDA_SPP_MAX_PACKET) + 2u];
    /* CAN link */
    hda_slcan_dec_t slcan;
    hda_isotp_t isotp;
    uint8_t isotp_rx[HDA_SPP_MAX_PACKET];
    uint8_t isotp_tx[HDA_SPP_MAX_PACKET];
    uint8_t stage[HDA_SPP_MAX_PACKET];
    hda_txq_t txq;
    uint8_t txq_buf[HDA_FSW_TXQ_BYTES];
    /* telemetry packet being built */
    uint8_t pkt[HDA_SPP_MAX_PACKET];
    /* multi-packet frame being assembled */
    hda_rowasm_t fasm;
    hda_msg_frame_hdr_t fhdr;
    float range[HDA_FPA_MAX_PIXELS];
    uint8_t flags[HDA_FPA_MAX_PIXELS];
    /* DEM being loaded */
    hda_rowasm_t lasm;
    float load_dem[HDA_DEM_MAX_CELLS];
    uint16_t load_hits[HDA_DEM_MAX_CELLS];
    /* map downlink */
    downlink_t dl;
} fsw_t;

static hda_ctx_t s_ctx; /* the library context: the whole memory budget of the map */
static fsw_t s_app;

/* Every indirect call of this file goes through one of these (never inlined), so that the stack
 * analysis (scripts/stack_report.py) knows the targets of each call site. */
#if defined(__GNUC__)
#define HDA_NOINLINE __attribute__((noinline))
#else
#define HDA_NOINLINE
#endif
static HDA_NOINLINE void link_rx_byte(uint8_t b) { s_app.link->rx_byte(b); }
static HDA_NOINLINE void link_poll(void) { s_app.link->poll(); }
static HDA_NOINLINE int link_send(const uint8_t *p, size_t n) { return s_app.link->send(p, n); }
static HDA_NOINLINE int link_room(size_t n) { return s_app.link->room(n); }
static HDA_NOINLINE int link_busy(void) { return s_app.link->busy(); }
static HDA_NOINLINE answer_t cmd_call(const cmd_t *c, const tc_t *tc) { return c->fn(tc); }
static HDA_NOINLINE int port_out(const uint8_t *p, size_t n) { return s_app.out(s_app.user, p, n); }

/* ------------------------------------------------------------ telemetry out */
/* Space packet of body_len bytes already at s_app.pkt + 6: header, CRC, out. */
static void send_tm(uint16_t apid, size_t body_len)
{
    size_t n = 0;
    if (hda_spp_encode(HDA_SPP_TYPE_TM, apid, s_app.tm_seq, s_app.pkt + HDA_SPP_HDR_LEN, body_len, s_app.pkt,
                       sizeof s_app.pkt, &n) != HDA_OK) {
        s_app.cnt[HDA_CNT_TX_DROPS]++;
        return;
    }
    s_app.tm_seq = (uint16_t)((s_app.tm_seq + 1u) % HDA_SPP_SEQ_MOD);
    if (link_send(s_app.pkt, n) != HDA_OK) {
        s_app.cnt[HDA_CNT_TX_DROPS]++;
        return;
    }
    s_app.cnt[HDA_CNT_TX_PACKETS]++;
}

static hda_wr_t body_writer(void)
{
    hda_wr_t w;
    hda_wr_init(&w, s_app.pkt + HDA_SPP_HDR_LEN, HDA_SPP_MAX_BODY);
    return w;
}

static void send_ack(uint16_t apid, uint16_t seq, int status, uint32_t info)
{
    hda_msg_ack_t a;
    hda_wr_t w = body_writer();
    a.apid = apid;
    a.seq = seq;
    a.status = (int32_t)status;
    a.info = info;
    (void)hda_msg_encode_ack(&w, &a);
    if (status < 0) {
        s_app.cnt[HDA_CNT_CMD_ERR]++;
        s_app.last_error = (int32_t)status;
        s_app.last_error_apid = apid;
    } else {
        s_app.cnt[HDA_CNT_CMD_OK]++;
    }
    send_tm(HDA_APID_ACK, w.n);
}

/* Counter of a rejection reason; HDA_ERR_FRAMING for a reason that has none. */
static int reject_counter(int *reason)
{
    switch (*reason) {
    case HDA_ERR_CRC: return HDA_CNT_REJ_CRC;
    case HDA_ERR_LENGTH: return HDA_CNT_REJ_LENGTH;
    case HDA_ERR_APID: return HDA_CNT_REJ_APID;
    case HDA_ERR_OVERFLOW: return HDA_CNT_REJ_OVERFLOW;
    case HDA_ERR_SEQUENCE: return HDA_CNT_REJ_SEQUENCE;
    case HDA_ERR_ABORTED: return HDA_CNT_REJ_SEQUENCE; /* a transfer dropped before its end */
    case HDA_ERR_VERSION: return HDA_CNT_REJ_VERSION;
    case HDA_ERR_MSG: return HDA_CNT_REJ_MSG;
    case HDA_ERR_TIMEOUT: return HDA_CNT_REJ_TIMEOUT;
    case HDA_ERR_FRAMING: return HDA_CNT_REJ_FRAMING;
    default: *reason = HDA_ERR_FRAMING; return HDA_CNT_REJ_FRAMING;
    }
}

static void reject(int reason, uint16_t apid, uint16_t seq)
{
    hda_msg_reject_t r;
    hda_wr_t w = body_writer();
    uint32_t total = 0;
    int k;
    s_app.cnt[reject_counter(&reason)]++;
    for (k = HDA_CNT_REJ_CRC; k <= HDA_CNT_REJ_TIMEOUT; k++) {
        total += s_app.cnt[k];
    }
    s_app.last_error = (int32_t)reason;
    s_app.last_error_apid = apid;
    r.reason = (int32_t)reason;
    r.apid = apid;
    r.seq = seq;
    r.total = total;
    (void)hda_msg_encode_reject(&w, &r);
    send_tm(HDA_APID_REJECT, w.n);
}

static answer_t ack(int status, uint32_t info)
{
    answer_t a;
    a.kind = ANS_ACK;
    a.status = status;
    a.info = info;
    return a;
}

static answer_t refuse(int reason)
{
    answer_t a;
    a.kind = ANS_REJECT;
    a.status = reason;
    a.info = 0;
    return a;
}

/* ------------------------------------------------------------ in-flight transfers */
/* A partial FRAME / LOAD_DEM that is dropped before its last block: one REJECT for the
 * transfer (its APID, sequence 0xFFFF: each block already had its ACK). */
static void transfer_drop(hda_rowasm_t *a, int reason)
{
    if (hda_rowasm_abort(a)) {
        reject(reason, a->apid, NO_HDR);
    }
}

/* ------------------------------------------------------------ map downlink */
static int map_cells(uint8_t map, const float **f, const uint16_t **c, const uint8_t **b)
{
    *f = NULL;
    *c = NULL;
    *b = NULL;
    switch (map) {
    case HDA_MAP_DEM: *f = hda_dem(&s_ctx); break;
    case HDA_MAP_DEM_RAW: *f = hda_dem_raw(&s_ctx); break;
    case HDA_MAP_CONF: *c = hda_confidence(&s_ctx); break;
    case HDA_MAP_CLASS: *b = hda_class_map(&s_ctx); break;
    case HDA_MAP_SAFE: *b = hda_safe_map(&s_ctx); break;
    default: return HDA_ERR_RANGE;
    }
    return (*f == NULL && *c == NULL && *b == NULL) ? HDA_ERR_NOT_INIT : HDA_OK;
}

/* Tiling of a map for a requested tile size (ICD 4.5). */
static int dl_plan(uint8_t map, uint32_t tile_bytes, dl_plan_t *p)
{
    const hda_grid_t *g = hda_get_grid(&s_ctx);
    const float *f;
    const uint16_t *c;
    const uint8_t *b;
    uint32_t row_bytes, tb, rpt;
    int rc;
    if (g == NULL) {
        return HDA_ERR_NOT_INIT;
    }
    rc = map_cells(map, &f, &c, &b);
    if (rc != HDA_OK) {
        return rc;
    }
    row_bytes = g->cols * hda_msg_map_elem(map);
    if (row_bytes == 0u || g->rows == 0u || g->rows > 0xFFFFu) {
        return HDA_ERR_RANGE; /* cannot happen for a decoded request on an initialised grid */
    }
    tb = (tile_bytes == 0u) ? HDA_MAP_DEFAULT_TILE_BYTES : tile_bytes;
    if (tb > HDA_SPP_MAX_BODY - TILE_HDR) {
        tb = HDA_SPP_MAX_BODY - TILE_HDR;
    }
    rpt = tb / row_bytes;
    if (rpt == 0u) {
        rpt = 1u;
    }
    if (rpt > g->rows) {
        rpt = g->rows;
    }
    p->map = map;
    p->rows_per_tile = (uint16_t)rpt;
    p->n_tiles = (uint16_t)((g->rows + rpt - 1u) / rpt);
    return HDA_OK;
}

/* One tile of a plan into a MAP_TILE packet. */
static int dl_send_tile(const dl_plan_t *p, uint16_t tile)
{
    const hda_grid_t *g = hda_get_grid(&s_ctx);
    hda_msg_map_tile_t th;
    hda_wr_t w;
    const float *fmap;
    const uint16_t *cmap;
    const uint8_t *bmap;
    uint32_t r0, nr;
    int rc;
    if (g == NULL) {
        return HDA_ERR_NOT_INIT;
    }
    rc = map_cells(p->map, &fmap, &cmap, &bmap);
    if (rc != HDA_OK) {
        return rc;
    }
    if (tile >= p->n_tiles) {
        return HDA_ERR_RANGE;
    }
    r0 = (uint32_t)tile * p->rows_per_tile;
    if (r0 >= g->rows) {
        return HDA_ERR_RANGE;
    }
    nr = g->rows - r0;
    if (nr > p->rows_per_tile) {
        nr = p->rows_per_tile;
    }
    th.map = p->map;
    th.elem = (uint8_t)hda_msg_map_elem(p->map);
    th.tile = tile;
    th.n_tiles = p->n_tiles;
    th.rows = (uint16_t)g->rows;
    th.cols = (uint16_t)g->cols;
    th.row0 = (uint16_t)r0;
    th.nrows = (uint16_t)nr;
    w = body_writer();
    (void)hda_msg_encode_map_tile_hdr(&w, &th);
    {
        size_t idx = (size_t)r0 * g->cols;
        const void *src = (fmap != NULL) ? (const void *)(fmap + idx)
                          : (cmap != NULL) ? (const void *)(cmap + idx) : (const void *)(bmap + idx);
        if (hda_msg_put_map_cells(&w, p->map, src, (size_t)nr * g->cols) != HDA_OK || w.err != 0) {
            return HDA_ERR_OVERFLOW;
        }
    }
    send_tm(HDA_APID_MAP_TILE, w.n);
    return HDA_OK;
}

/* The download ends: its one ACK (info: tiles of the map when complete, else tiles sent). */
static void dl_end(int status)
{
    s_app.dl.state = DL_IDLE;
    send_ack(s_app.dl.apid, s_app.dl.seq, status, status == HDA_OK ? s_app.dl.plan.n_tiles : s_app.dl.next);
}

/* Tiles while the link can take them; the ACK after the last one. Bounded by the tile count. */
static void dl_step(void)
{
    uint32_t guard;
    for (guard = 0; guard <= 0xFFFFu && s_app.dl.state == DL_STREAM; guard++) {
        int rc;
        if (!link_room(HDA_SPP_MAX_PACKET)) {
            break;
        }
        rc = dl_send_tile(&s_app.dl.plan, s_app.dl.next);
        if (rc != HDA_OK) {
            dl_end(rc);
            break;
        }
        s_app.dl.next++;
        if (s_app.dl.next >= s_app.dl.plan.n_tiles) {
            dl_end(HDA_OK);
        }
        link_poll();
    }
}

static void dl_abort(void)
{
    if (s_app.dl.state == DL_STREAM) {
        dl_end(HDA_ERR_ABORTED);
    }
}

/* ------------------------------------------------------------ commands */
/* CONFIGURE and RESET end whatever was in flight, each with its answer, before they execute. */
static void drop_transfers(void)
{
    transfer_drop(&s_app.fasm, HDA_ERR_ABORTED);
    transfer_drop(&s_app.lasm, HDA_ERR_ABORTED);
    s_app.resync_n = 0;
}

static answer_t cmd_configure(const tc_t *tc)
{
    hda_config_t cfg;
    if (hda_msg_decode_config(tc->body, tc->len, &cfg) != HDA_OK) {
        return refuse(HDA_ERR_MSG);
    }
    drop_transfers();
    return ack(hda_init(&s_ctx, &cfg), (uint32_t)sizeof(hda_ctx_t));
}

static answer_t cmd_reset(const tc_t *tc)
{
    hda_msg_reset_t r;
    if (hda_msg_decode_reset(tc->body, tc->len, &r) != HDA_OK || r.mode != 0u) {
        return refuse(HDA_ERR_MSG); /* mode: 0 is the only one (ICD 4) */
    }
    drop_transfers();
    return ack(hda_reset(&s_ctx), 0);
}

/* 1 when a frame (number, time) may follow (n0, t0): the plausibility window of ICD 4.2. */
static int in_window(uint32_t n0, double t0, uint32_t number, double time_s)
{
    double dt = time_s - t0;
    return number > n0 && number - n0 <= s_app.cfg.frame_gap_max && isfinite(time_s) && dt > 0.0 &&
           dt <= 1e-3 * (double)s_app.cfg.time_gap_max_ms;
}

/* The plausibility window for the next frame of a map, and the resynchronisation of a map of
 * one frame (ICD 4.2). A refused frame moves no order state of the library. */
static int frame_order(const hda_msg_frame_hdr_t *fh)
{
    if (s_ctx.magic != HDA_CTX_MAGIC || s_ctx.state != HDA_STATE_ACCUM || s_ctx.frames == 0u ||
        fh->cols != s_ctx.cfg.sensor.cols || fh->rows != s_ctx.cfg.sensor.rows || !isfinite(fh->time_s)) {
        s_app.resync_n = 0;
        return HDA_OK; /* no order yet, or a frame the library refuses for another reason */
    }
    if (in_window(s_ctx.last_number, s_ctx.last_time_s, fh->number, fh->time_s)) {
        s_app.resync_n = 0;
        return HDA_OK;
    }
    if (s_app.resync_n > 0u && in_window(s_app.resync_number, s_app.resync_time_s, fh->number, fh->time_s)) {
        s_app.resync_n++;
    } else {
        s_app.resync_n = 1u;
    }
    s_app.resync_number = fh->number;
    s_app.resync_time_s = fh->time_s;
    if (s_app.resync_n >= HDA_FSW_RESYNC_FRAMES && s_ctx.frames == 1u) {
        /* the one frame of the map is contradicted by consistent later frames: it was the
         * outlier. The map restarts with this frame as its anchor. */
        s_app.resync_n = 0;
        return hda_reset(&s_ctx);
    }
    return HDA_ERR_FRAME_ORDER;
}

static answer_t frame_complete(void)
{
    hda_frame_t fr;
    hda_frame_result_t res;
    hda_wr_t w;
    int rc;
    fr.number = s_app.fhdr.number;
    fr.time_s = s_app.fhdr.time_s;
    fr.cols = s_app.fhdr.cols;
    fr.rows = s_app.fhdr.rows;
    fr.range = s_app.range;
    fr.flags = s_app.fhdr.has_flags ? s_app.flags : NULL;
    fr.prior = s_app.fhdr.prior;
    memset(&res, 0, sizeof res);
    res.number = fr.number;
    res.pose = fr.prior;
    rc = frame_order(&s_app.fhdr);
    if (rc == HDA_OK) {
        rc = (s_app.cfg.push != NULL) ? s_app.cfg.push(s_app.cfg.push_user, &s_ctx, &fr, &res)
                                      : hda_push_frame(&s_ctx, &fr, &res);
    }
    w = body_writer();
    (void)hda_msg_encode_pose_tm(&w, (int32_t)rc, &res);
    send_tm(HDA_APID_POSE, w.n);
    return ack(rc, (s_ctx.magic == HDA_CTX_MAGIC) ? s_ctx.frames : 0u);
}

static answer_t cmd_frame(const tc_t *tc)
{
    hda_msg_frame_hdr_t fh;
    hda_rowasm_key_t key;
    const uint8_t *payload = NULL;
    size_t cells, off, k;
    uint32_t flags = 0;
    int rc;
    if (hda_msg_decode_frame(tc->body, tc->len, &fh, &payload) != HDA_OK) {
        return refuse(HDA_ERR_MSG);
    }
    if ((size_t)fh.cols * fh.rows > HDA_FPA_MAX_PIXELS || fh.cols > HDA_FPA_MAX_COLS || fh.rows > HDA_FPA_MAX_ROWS) {
        return ack(HDA_ERR_FRAME_SIZE, 0);
    }
    key.id = fh.number;
    key.rows = fh.rows;
    key.cols = fh.cols;
    key.format = fh.format;
    key.extra = fh.has_flags;
    rc = hda_rowasm_block(&s_app.fasm, &key, fh.row0, fh.nrows, s_app.now_ms, &flags);
    if (flags & HDA_ROWASM_FLAG_RESTARTED) {
        reject(HDA_ERR_ABORTED, HDA_APID_FRAME, NO_HDR); /* the unfinished frame is dropped */
    }
    if (rc < 0) {
        return refuse(rc == HDA_ERR_SEQUENCE ? HDA_ERR_SEQUENCE : HDA_ERR_MSG);
    }
    if (fh.row0 == 0u) {
        s_app.fhdr = fh;
    }
    cells = (size_t)fh.cols * fh.nrows;
    off = (size_t)fh.cols * fh.row0;
    hda_msg_ranges_to_float(payload, fh.format, fh.range_scale, cells, s_app.range + off);
    if (fh.has_flags) {
        const uint8_t *fl = payload + cells * hda_msg_range_size(fh.format);
        for (k = 0; k < cells; k++) {
            s_app.flags[off + k] = fl[k];
        }
    }
    if (rc == HDA_ROWASM_MORE) {
        return ack(HDA_OK, s_app.fasm.next_row);
    }
    return frame_complete();
}

/* FINISH_DEM: the finish, then (when it succeeded) the map frame against its anchor in ANCHOR, then the ACK. */
static answer_t cmd_finish(const tc_t *tc)
{
    const int rc = (s_app.cfg.finish != NULL) ? s_app.cfg.finish(s_app.cfg.finish_user, &s_ctx) : hda_finish_dem(&s_ctx);
    hda_reanchor_t ra;
    (void)tc;
    if (rc == HDA_OK && hda_reanchor_result(&s_ctx, &ra) == HDA_OK) {
        hda_wr_t w = body_writer();
        if (hda_msg_encode_anchor(&w, &ra) == HDA_OK) {
            send_tm(HDA_APID_ANCHOR, w.n);
        } else {
            s_app.cnt[HDA_CNT_TX_DROPS]++; /* cannot happen: the body is of fixed length */
        }
    }
    return ack(rc, 0);
}

static answer_t cmd_haa(const tc_t *tc)
{
    hda_haa_params_t p;
    hda_haa_result_t res;
    hda_wr_t w;
    int rc;
    if (hda_msg_decode_haa(tc->body, tc->len, &p) != HDA_OK) {
        return refuse(HDA_ERR_MSG);
    }
    memset(&res, 0, sizeof res);
    rc = hda_run_haa(&s_ctx, &p, &res);
    w = body_writer();
    if (hda_msg_encode_sites(&w, (int32_t)rc, &res) == HDA_OK) {
        send_tm(HDA_APID_SITES, w.n);
    } else {
        s_app.cnt[HDA_CNT_TX_DROPS]++; /* cannot happen: hda_run_haa returns at most HDA_MAX_SITES */
    }
    return ack(rc, res.n_sites);
}

static answer_t cmd_load_dem(const tc_t *tc)
{
    hda_msg_load_dem_t lh;
    hda_rowasm_key_t key;
    const hda_grid_t *g;
    const uint8_t *data = NULL;
    size_t off;
    uint32_t flags = 0;
    int rc;
    if (hda_msg_decode_load_dem(tc->body, tc->len, &lh, &data) != HDA_OK) {
        return refuse(HDA_ERR_MSG);
    }
    g = hda_get_grid(&s_ctx);
    if (g == NULL) {
        return ack(HDA_ERR_NOT_INIT, 0);
    }
    if (lh.rows != g->rows || lh.cols != g->cols) {
        return ack(HDA_ERR_DEM_SHAPE, 0); /* the shape, not only rows x cols (ICD 4.6), as hda_load_dem */
    }
    key.id = 0;
    key.rows = lh.rows;
    key.cols = lh.cols;
    key.format = 0;
    key.extra = lh.has_hits;
    rc = hda_rowasm_block(&s_app.lasm, &key, lh.row0, lh.nrows, s_app.now_ms, &flags);
    if (flags & HDA_ROWASM_FLAG_RESTARTED) {
        reject(HDA_ERR_ABORTED, HDA_APID_LOAD_DEM, NO_HDR);
    }
    if (rc < 0) {
        return refuse(rc == HDA_ERR_SEQUENCE ? HDA_ERR_SEQUENCE : HDA_ERR_MSG);
    }
    off = (size_t)lh.row0 * lh.cols;
    hda_msg_load_dem_cells(data, &lh, s_app.load_dem + off, s_app.load_hits + off);
    if (rc == HDA_ROWASM_MORE) {
        return ack(HDA_OK, s_app.lasm.next_row);
    }
    return ack(hda_load_dem(&s_ctx, s_app.load_dem, lh.has_hits ? s_app.load_hits : NULL, lh.rows, lh.cols), 0);
}

static answer_t cmd_map_request(const tc_t *tc)
{
    hda_msg_map_req_t q;
    dl_plan_t plan;
    answer_t a;
    int rc;
    if (hda_msg_decode_map_req(tc->body, tc->len, &q) != HDA_OK) {
        return refuse(HDA_ERR_MSG);
    }
    rc = dl_plan(q.map, q.tile_bytes, &plan);
    if (rc != HDA_OK) {
        return ack(rc, 0);
    }
    if (q.tile == 0xFFFFu) {
        /* all tiles: streamed by dl_step as the link drains, then the ACK */
        s_app.dl.state = DL_STREAM;
        s_app.dl.plan = plan;
        s_app.dl.next = 0;
        s_app.dl.apid = tc->apid;
        s_app.dl.seq = tc->seq;
        dl_step();
        a.kind = ANS_DEFERRED; /* the download sends this request's ACK when it ends */
        a.status = HDA_OK;
        a.info = 0;
        return a;
    }
    if (q.tile >= plan.n_tiles) {
        return ack(HDA_ERR_RANGE, plan.n_tiles);
    }
    rc = dl_send_tile(&plan, q.tile);
    return ack(rc, plan.n_tiles);
}

static answer_t cmd_status(const tc_t *tc)
{
    hda_msg_status_t st;
    hda_wr_t w;
    (void)tc;
    memset(&st, 0, sizeof st);
    st.state = (s_ctx.magic == HDA_CTX_MAGIC) ? s_ctx.state : 0u;
    st.frames = (s_ctx.magic == HDA_CTX_MAGIC) ? s_ctx.frames : 0u;
    st.last_error = s_app.last_error;
    st.last_error_apid = s_app.last_error_apid;
    st.link = (uint16_t)s_app.cfg.link;
    st.ctx_bytes = (uint64_t)sizeof(hda_ctx_t);
    st.uptime_ms = s_app.now_ms - s_app.start_ms;
    st.version = ((uint32_t)HDA_VERSION_MAJOR << 16) | (uint32_t)HDA_VERSION_MINOR;
    st.n_counters = (uint32_t)HDA_CNT_N;
    memcpy(st.cnt, s_app.cnt, sizeof st.cnt);
    w = body_writer();
    (void)hda_msg_encode_status(&w, &st);
    send_tm(HDA_APID_STATUS, w.n);
    return ack(HDA_OK, 0);
}

static answer_t cmd_shutdown(const tc_t *tc)
{
    (void)tc;
    s_app.shutdown = 1;
    return ack(HDA_OK, 0);
}

/* The command table: the one place that knows the telecommands (ICD section 4). */
static const cmd_t s_cmds[] = {
    { HDA_APID_CONFIGURE, LEN_EXACT, DLP_ABORT, HDA_MSG_CONFIG_LEN, cmd_configure },
    { HDA_APID_RESET, LEN_EXACT, DLP_ABORT, HDA_MSG_RESET_LEN, cmd_reset },
    { HDA_APID_FRAME, LEN_MIN, DLP_ABORT, HDA_MSG_FRAME_HDR_LEN, cmd_frame },
    { HDA_APID_FINISH_DEM, LEN_EXACT, DLP_ABORT, HDA_MSG_EMPTY_LEN, cmd_finish },
    { HDA_APID_RUN_HAA, LEN_EXACT, DLP_ABORT, HDA_MSG_HAA_LEN, cmd_haa },
    { HDA_APID_LOAD_DEM, LEN_MIN, DLP_ABORT, HDA_MSG_LOAD_DEM_HDR_LEN, cmd_load_dem },
    { HDA_APID_MAP_REQUEST, LEN_EXACT, DLP_BUSY, HDA_MSG_MAP_REQ_LEN, cmd_map_request },
    { HDA_APID_STATUS_REQUEST, LEN_EXACT, DLP_SERVE, HDA_MSG_EMPTY_LEN, cmd_status },
    { HDA_APID_SHUTDOWN, LEN_EXACT, DLP_ABORT, HDA_MSG_EMPTY_LEN, cmd_shutdown },
};
#define N_CMDS (sizeof s_cmds / sizeof s_cmds[0])

static const cmd_t *find_cmd(uint16_t apid)
{
    size_t i;
    for (i = 0; i < N_CMDS; i++) {
        if (s_cmds[i].apid == apid) {
            return &s_cmds[i];
        }
    }
    return NULL;
}

/* Run one command; exactly one ACK or REJECT comes of it (now, or from the downlink). */
static void dispatch(const cmd_t *c, const tc_t *tc)
{
    answer_t a;
    if ((c->len_rule == LEN_EXACT && tc->len != c->len) || (c->len_rule == LEN_MIN && tc->len < c->len)) {
        reject(HDA_ERR_MSG, tc->apid, tc->seq);
        return;
    }
    if (s_app.dl.state == DL_STREAM) {
        if (c->dl_policy == DLP_BUSY) {
            send_ack(tc->apid, tc->seq, HDA_ERR_BUSY, 0);
            return;
        }
        if (c->dl_policy == DLP_ABORT) {
            dl_abort();
        }
    }
    a = cmd_call(c, tc);
    if (a.kind == ANS_REJECT) {
        reject(a.status, tc->apid, tc->seq);
    } else if (a.kind == ANS_ACK) {
        send_ack(tc->apid, tc->seq, a.status, a.info);
    }
}

/* One whole packet from the deframer. */
static void on_packet(const uint8_t *p, size_t n)
{
    hda_spp_hdr_t h;
    const cmd_t *c;
    tc_t tc;
    int rc = hda_spp_decode(p, n, &h, &tc.body, &tc.len);
    if (rc != HDA_OK) {
        if (n >= HDA_SPP_HDR_LEN) {
            reject(rc, h.apid, h.seq_count);
        } else {
            reject(rc, NO_HDR, NO_HDR);
        }
        return;
    }
    c = (h.type == HDA_SPP_TYPE_TC) ? find_cmd(h.apid) : NULL;
    if (c == NULL) {
        reject(HDA_ERR_APID, h.apid, h.seq_count);
        return;
    }
    if (s_app.have_tc_seq && h.seq_count != s_app.tc_seq_next) {
        s_app.cnt[HDA_CNT_SEQ_GAPS]++;
    }
    s_app.have_tc_seq = 1;
    s_app.tc_seq_next = (uint16_t)((h.seq_count + 1u) % HDA_SPP_SEQ_MOD);
    s_app.cnt[HDA_CNT_RX_PACKETS]++;
    tc.apid = h.apid;
    tc.seq = h.seq_count;
    dispatch(c, &tc);
}

/* ------------------------------------------------------------ serial link */
static void serial_rx_byte(uint8_t b)
{
    int rc = hda_cobs_dec_byte(&s_app.cobs, b);
    if (rc == 1) {
        on_packet(s_app.cobs.buf, s_app.cobs.len);
    } else if (rc < 0) {
        reject(rc, NO_HDR, NO_HDR);
    }
}

static void serial_poll(void)
{
    if (hda_cobs_dec_busy(&s_app.cobs) && s_app.now_ms - s_app.last_rx_ms >= s_app.cfg.byte_timeout_ms) {
        hda_cobs_dec_reset(&s_app.cobs);
        reject(HDA_ERR_TIMEOUT, NO_HDR, NO_HDR);
    }
}

static int serial_send(const uint8_t *pkt, size_t n)
{
    size_t m = 0;
    if (hda_cobs_encode(pkt, n, s_app.enc, sizeof s_app.enc - 1u, &m) != HDA_OK) {
        return HDA_ERR_OVERFLOW;
    }
    s_app.enc[m++] = 0u;
    return (port_out(s_app.enc, m) == 0) ? HDA_OK : HDA_ERR_IO;
}

static int serial_room(size_t n)
{
    (void)n;
    return 1; /* the port writes whole packets (blocking) */
}

static int serial_busy(void) { return 0; }

static const link_ops_t s_serial_ops = { serial_rx_byte, serial_poll, serial_send, serial_room, serial_busy };

/* ------------------------------------------------------------ CAN link */
static int can_send(void *user, const hda_can_frame_t *f)
{
    char line[HDA_SLCAN_MAX_LINE + 1u];
    size_t n = 0;
    (void)user;
    if (hda_slcan_encode(f, line, sizeof line, &n) != HDA_OK) {
        return -1;
    }
    return port_out((const uint8_t *)line, n);
}

static void slcan_command(const char *line)
{
    static const uint8_t ok[1] = { '\r' };
    static const uint8_t ver[6] = { 'V', '1', '0', '1', '3', '\r' };
    s_app.cnt[HDA_CNT_SLCAN_CMDS]++;
    if (line[0] == 'V') {
        (void)port_out(ver, sizeof ver);
    } else {
        (void)port_out(ok, sizeof ok);
    }
}

/* ISO-TP events the transport only counts: telemetry lost (no flow control in N_Bs, aborted by the
 * peer, send error) is a tx_drop; a reception dropped for a new one is reported. */
typedef struct isotp_marks {
    uint32_t err_timeout, tx_timeouts, err_tx, rx_restarts;
} isotp_marks_t;

static isotp_marks_t isotp_mark(void)
{
    isotp_marks_t m;
    m.err_timeout = s_app.isotp.err_timeout;
    m.tx_timeouts = s_app.isotp.tx_timeouts;
    m.err_tx = s_app.isotp.err_tx;
    m.rx_restarts = s_app.isotp.rx_restarts;
    return m;
}

/* Returns 1 when telemetry was lost since m (the transport's return code is then about that). */
static int isotp_account(const isotp_marks_t *m)
{
    uint32_t lost = (s_app.isotp.tx_timeouts - m->tx_timeouts) + (s_app.isotp.err_tx - m->err_tx);
    uint32_t k;
    s_app.cnt[HDA_CNT_TX_DROPS] += lost;
    for (k = s_app.isotp.rx_restarts - m->rx_restarts; k > 0u; k--) {
        reject(HDA_ERR_ABORTED, NO_HDR, NO_HDR); /* the interrupted reception */
    }
    return lost > 0u;
}

static void can_drive_tx(void)
{
    isotp_marks_t m = isotp_mark();
    size_t n = 0;
    int rc;
    (void)hda_isotp_poll(&s_app.isotp, s_app.now_ms);
    (void)isotp_account(&m);
    /* N_Cr: a telecommand abandoned part way (N_Bs expiries were counted as tx_drops above) */
    if ((s_app.isotp.err_timeout - m.err_timeout) > (s_app.isotp.tx_timeouts - m.tx_timeouts)) {
        reject(HDA_ERR_TIMEOUT, NO_HDR, NO_HDR);
    }
    if (hda_isotp_tx_busy(&s_app.isotp) || hda_txq_count(&s_app.txq) == 0u) {
        return;
    }
    if (hda_txq_get(&s_app.txq, s_app.stage, sizeof s_app.stage, &n) != HDA_OK) {
        s_app.cnt[HDA_CNT_TX_DROPS]++;
        return;
    }
    m = isotp_mark();
    rc = hda_isotp_send(&s_app.isotp, s_app.stage, n, s_app.now_ms);
    if (rc == HDA_OK) {
        (void)hda_isotp_poll(&s_app.isotp, s_app.now_ms);
    }
    if (!isotp_account(&m) && rc != HDA_OK) {
        s_app.cnt[HDA_CNT_TX_DROPS]++;
    }
}

static void can_rx_byte(uint8_t b)
{
    hda_can_frame_t f;
    int rc = hda_slcan_dec_byte(&s_app.slcan, b, &f);
    if (rc == 1) {
        isotp_marks_t m = isotp_mark();
        s_app.cnt[HDA_CNT_CAN_FRAMES]++;
        rc = hda_isotp_on_frame(&s_app.isotp, &f, s_app.now_ms);
        if (isotp_account(&m)) {
            rc = 0; /* a flow control that ended our transfer: a tx_drop, not a rejected telecommand */
        }
        if (rc == 1) {
            on_packet(s_app.isotp.rx_buf, s_app.isotp.rx_len);
        } else if (rc < 0) {
            reject(rc, NO_HDR, NO_HDR);
        }
        can_drive_tx();
    } else if (rc == 2) {
        slcan_command(s_app.slcan.line);
    } else if (rc < 0) {
        reject(HDA_ERR_FRAMING, NO_HDR, NO_HDR);
    }
}

static void can_poll(void)
{
    if (hda_slcan_dec_busy(&s_app.slcan) && s_app.now_ms - s_app.last_rx_ms >= s_app.cfg.byte_timeout_ms) {
        hda_slcan_dec_reset(&s_app.slcan);
        reject(HDA_ERR_TIMEOUT, NO_HDR, NO_HDR);
    }
    can_drive_tx();
}

/* Queued only: the transfer is started by can_drive_tx (after each received frame and at each poll),
 * which itself queues REJECTs, so sending never calls back into it. */
static int can_send_pkt(const uint8_t *pkt, size_t n) { return hda_txq_put(&s_app.txq, pkt, n); }

static int can_room(size_t n) { return hda_txq_room(&s_app.txq, n); }

static int can_busy(void) { return hda_txq_count(&s_app.txq) > 0u || hda_isotp_tx_busy(&s_app.isotp); }

static const link_ops_t s_can_ops = { can_rx_byte, can_poll, can_send_pkt, can_room, can_busy };

/* ------------------------------------------------------------ public */
void hda_fsw_cfg_default(hda_fsw_cfg_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->link = HDA_LINK_SERIAL;
    cfg->can_tc_id = HDA_CAN_ID_TC;
    cfg->can_tm_id = HDA_CAN_ID_TM;
    cfg->can_fd = 1;
    cfg->isotp_timeout_ms = 1000;
    cfg->byte_timeout_ms = 500;
    cfg->frame_timeout_ms = 5000;
    cfg->frame_gap_max = HDA_FSW_FRAME_GAP_MAX;
    cfg->time_gap_max_ms = HDA_FSW_TIME_GAP_MAX_MS;
    cfg->push = NULL; /* hda_push_frame */
    cfg->push_user = NULL;
    cfg->finish = NULL; /* hda_finish_dem */
    cfg->finish_user = NULL;
}

int hda_fsw_init(const hda_fsw_cfg_t *cfg, hda_fsw_out_fn out, void *user, uint32_t now_ms)
{
    hda_isotp_cfg_t ic;
    int rc;
    if (cfg == NULL || out == NULL) {
        return HDA_ERR_NULL;
    }
    if ((cfg->link != HDA_LINK_SERIAL && cfg->link != HDA_LINK_CAN) || cfg->frame_gap_max == 0u ||
        cfg->time_gap_max_ms == 0u) {
        return HDA_ERR_RANGE;
    }
    memset(&s_app, 0, sizeof s_app);
    s_app.cfg = *cfg;
    s_app.link = (cfg->link == HDA_LINK_SERIAL) ? &s_serial_ops : &s_can_ops;
    s_app.out = out;
    s_app.user = user;
    s_app.now_ms = now_ms;
    s_app.start_ms = now_ms;
    s_app.last_rx_ms = now_ms;
    hda_rowasm_init(&s_app.fasm, HDA_APID_FRAME);
    hda_rowasm_init(&s_app.lasm, HDA_APID_LOAD_DEM);
    hda_cobs_dec_init(&s_app.cobs, s_app.cobs_buf, sizeof s_app.cobs_buf);
    hda_slcan_dec_init(&s_app.slcan);
    rc = hda_txq_init(&s_app.txq, s_app.txq_buf, sizeof s_app.txq_buf);
    if (rc != HDA_OK) {
        return rc;
    }
    memset(&ic, 0, sizeof ic);
    ic.rx_id = cfg->can_tc_id;
    ic.tx_id = cfg->can_tm_id;
    ic.ext = (uint8_t)(cfg->can_tc_id > HDA_CAN_SFF_MASK || cfg->can_tm_id > HDA_CAN_SFF_MASK);
    ic.fd = (uint8_t)(cfg->can_fd != 0u);
    ic.brs = ic.fd;
    ic.frame_len = ic.fd ? 64u : 8u;
    ic.block_size = 0;
    ic.st_min = 0;
    ic.timeout_ms = cfg->isotp_timeout_ms;
    return hda_isotp_init(&s_app.isotp, &ic, s_app.isotp_rx, sizeof s_app.isotp_rx, s_app.isotp_tx,
                          sizeof s_app.isotp_tx, can_send, NULL);
}

void hda_fsw_rx(const uint8_t *data, size_t n, uint32_t now_ms)
{
    size_t i;
    if (data == NULL || s_app.link == NULL) {
        return;
    }
    s_app.now_ms = now_ms;
    if (n > 0u) {
        s_app.last_rx_ms = now_ms;
    }
    for (i = 0; i < n; i++) {
        s_app.cnt[HDA_CNT_RX_BYTES]++;
        link_rx_byte(data[i]);
    }
    hda_fsw_poll(now_ms);
}

void hda_fsw_poll(uint32_t now_ms)
{
    if (s_app.link == NULL) {
        return;
    }
    s_app.now_ms = now_ms;
    link_poll();
    if (hda_rowasm_expired(&s_app.fasm, now_ms, s_app.cfg.frame_timeout_ms)) {
        transfer_drop(&s_app.fasm, HDA_ERR_TIMEOUT);
    }
    if (hda_rowasm_expired(&s_app.lasm, now_ms, s_app.cfg.frame_timeout_ms)) {
        transfer_drop(&s_app.lasm, HDA_ERR_TIMEOUT);
    }
    dl_step();
    link_poll();
}

int hda_fsw_shutdown_requested(void) { return s_app.shutdown && !hda_fsw_tx_pending(); }

int hda_fsw_tx_pending(void)
{
    return s_app.link != NULL && (s_app.dl.state == DL_STREAM || link_busy());
}

const uint32_t *hda_fsw_counters(void) { return s_app.cnt; }

hda_ctx_t *hda_fsw_ctx(void) { return &s_ctx; }
