/* hda_fsw application: link deframing, command dispatch, telemetry. */
#include <string.h>

#include "app/fsw.h"
#include "hda/hda_status.h"
#include "link/can.h"
#include "link/cobs.h"
#include "link/isotp.h"
#include "link/slcan.h"
#include "link/spp.h"
#include "link/wire.h"

#define NO_HDR 0xFFFFu
#define TILE_HDR HDA_MSG_MAP_TILE_HDR_LEN

typedef struct fsw {
    hda_fsw_cfg_t cfg;
    hda_fsw_out_fn out;
    void *user;
    uint32_t now_ms, start_ms, last_rx_ms;
    uint32_t cnt[HDA_CNT_N];
    int32_t last_error;
    uint16_t last_error_apid;
    uint16_t tm_seq;
    uint16_t tc_seq_next;
    uint8_t have_tc_seq;
    uint8_t configured;
    uint8_t shutdown;
    /* serial link */
    hda_cobs_dec_t cobs;
    uint8_t cobs_buf[HDA_SPP_MAX_PACKET];
    uint8_t enc[HDA_COBS_MAX_ENCODED(HDA_SPP_MAX_PACKET) + 2u];
    /* CAN link */
    hda_slcan_dec_t slcan;
    hda_isotp_t isotp;
    uint8_t isotp_rx[HDA_SPP_MAX_PACKET];
    uint8_t isotp_tx[HDA_SPP_MAX_PACKET];
    uint8_t txq[HDA_FSW_TXQ_BYTES];
    size_t txq_head, txq_used;
    /* packet being built */
    uint8_t pkt[HDA_SPP_MAX_PACKET];
    /* multi-packet frame being assembled */
    hda_msg_frame_hdr_t fhdr;
    uint8_t frame_active;
    uint32_t frame_next_row;
    uint32_t frame_last_ms;
    float range[HDA_FPA_MAX_PIXELS];
    uint8_t flags[HDA_FPA_MAX_PIXELS];
    /* DEM being loaded */
    hda_msg_load_dem_t lhdr;
    uint8_t load_active;
    uint32_t load_next_row;
    float load_dem[HDA_DEM_MAX_CELLS];
    uint16_t load_hits[HDA_DEM_MAX_CELLS];
    /* map downlink in progress (tile = 0xFFFF: all tiles) */
    uint8_t dl_active;
    uint8_t dl_map;
    uint16_t dl_next, dl_ntiles, dl_rows_per_tile;
    uint16_t dl_apid, dl_seq;
} fsw_t;

static hda_ctx_t s_ctx; /* the library context: the whole memory budget of the map */
static fsw_t s_app;

/* ------------------------------------------------------------ telemetry out */
static int txq_room(size_t n) { return HDA_FSW_TXQ_BYTES - s_app.txq_used >= n + 4u; }

static void txq_put(const uint8_t *p, size_t n)
{
    uint8_t len[4];
    size_t i, tail;
    hda_put_be32(len, (uint32_t)n);
    tail = (s_app.txq_head + s_app.txq_used) % HDA_FSW_TXQ_BYTES;
    for (i = 0; i < 4u; i++) {
        s_app.txq[tail] = len[i];
        tail = (tail + 1u) % HDA_FSW_TXQ_BYTES;
    }
    for (i = 0; i < n; i++) {
        s_app.txq[tail] = p[i];
        tail = (tail + 1u) % HDA_FSW_TXQ_BYTES;
    }
    s_app.txq_used += n + 4u;
}

static size_t txq_get(uint8_t *p, size_t cap)
{
    uint8_t len[4];
    size_t i, n;
    if (s_app.txq_used < 4u) {
        return 0;
    }
    for (i = 0; i < 4u; i++) {
        len[i] = s_app.txq[(s_app.txq_head + i) % HDA_FSW_TXQ_BYTES];
    }
    n = hda_get_be32(len);
    s_app.txq_head = (s_app.txq_head + 4u) % HDA_FSW_TXQ_BYTES;
    for (i = 0; i < n; i++) {
        uint8_t b = s_app.txq[s_app.txq_head];
        if (i < cap) {
            p[i] = b;
        }
        s_app.txq_head = (s_app.txq_head + 1u) % HDA_FSW_TXQ_BYTES;
    }
    s_app.txq_used -= n + 4u;
    return (n <= cap) ? n : 0u;
}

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
    if (s_app.cfg.link == HDA_LINK_SERIAL) {
        size_t m = 0;
        if (hda_cobs_encode(s_app.pkt, n, s_app.enc, sizeof s_app.enc - 1u, &m) != HDA_OK) {
            s_app.cnt[HDA_CNT_TX_DROPS]++;
            return;
        }
        s_app.enc[m++] = 0u;
        if (s_app.out(s_app.user, s_app.enc, m) != 0) {
            s_app.cnt[HDA_CNT_TX_DROPS]++;
            return;
        }
    } else {
        if (!txq_room(n)) {
            s_app.cnt[HDA_CNT_TX_DROPS]++;
            return;
        }
        txq_put(s_app.pkt, n);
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

static void reject(int reason, uint16_t apid, uint16_t seq)
{
    hda_msg_reject_t r;
    hda_wr_t w = body_writer();
    uint32_t total = 0;
    int k;
    switch (reason) {
    case HDA_ERR_CRC: s_app.cnt[HDA_CNT_REJ_CRC]++; break;
    case HDA_ERR_LENGTH: s_app.cnt[HDA_CNT_REJ_LENGTH]++; break;
    case HDA_ERR_APID: s_app.cnt[HDA_CNT_REJ_APID]++; break;
    case HDA_ERR_OVERFLOW: s_app.cnt[HDA_CNT_REJ_OVERFLOW]++; break;
    case HDA_ERR_SEQUENCE: s_app.cnt[HDA_CNT_REJ_SEQUENCE]++; break;
    case HDA_ERR_VERSION: s_app.cnt[HDA_CNT_REJ_VERSION]++; break;
    case HDA_ERR_MSG: s_app.cnt[HDA_CNT_REJ_MSG]++; break;
    case HDA_ERR_TIMEOUT: s_app.cnt[HDA_CNT_REJ_TIMEOUT]++; break;
    case HDA_ERR_FRAMING: s_app.cnt[HDA_CNT_REJ_FRAMING]++; break;
    default:
        reason = HDA_ERR_FRAMING;
        s_app.cnt[HDA_CNT_REJ_FRAMING]++;
        break;
    }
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

/* ------------------------------------------------------------ commands */
static void cmd_configure(const hda_spp_hdr_t *h, const uint8_t *b, size_t n)
{
    hda_config_t cfg;
    int rc;
    if (hda_msg_decode_config(b, n, &cfg) != HDA_OK) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
    s_app.frame_active = 0;
    s_app.load_active = 0;
    s_app.dl_active = 0;
    rc = hda_init(&s_ctx, &cfg);
    s_app.configured = (uint8_t)(rc == HDA_OK);
    send_ack(h->apid, h->seq_count, rc, (uint32_t)sizeof(hda_ctx_t));
}

static void cmd_reset(const hda_spp_hdr_t *h, size_t n)
{
    int rc;
    if (n != HDA_MSG_RESET_LEN) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
    s_app.frame_active = 0;
    s_app.load_active = 0;
    s_app.dl_active = 0;
    rc = hda_reset(&s_ctx);
    send_ack(h->apid, h->seq_count, rc, 0);
}

static void cmd_frame(const hda_spp_hdr_t *h, const uint8_t *b, size_t n)
{
    hda_msg_frame_hdr_t fh;
    const uint8_t *payload = NULL;
    size_t cells, off, k;
    hda_frame_t fr;
    hda_frame_result_t res;
    hda_wr_t w;
    int rc;
    if (hda_msg_decode_frame(b, n, &fh, &payload) != HDA_OK) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
    if ((size_t)fh.cols * fh.rows > HDA_FPA_MAX_PIXELS || fh.cols > HDA_FPA_MAX_COLS || fh.rows > HDA_FPA_MAX_ROWS) {
        send_ack(h->apid, h->seq_count, HDA_ERR_FRAME_SIZE, 0);
        return;
    }
    if (fh.row0 == 0u) {
        if (s_app.frame_active) {
            reject(HDA_ERR_SEQUENCE, h->apid, h->seq_count); /* the old partial frame is dropped */
        }
        s_app.fhdr = fh;
        s_app.frame_active = 1;
        s_app.frame_next_row = 0;
    } else if (!s_app.frame_active || fh.row0 != s_app.frame_next_row || fh.number != s_app.fhdr.number ||
               fh.cols != s_app.fhdr.cols || fh.rows != s_app.fhdr.rows || fh.format != s_app.fhdr.format ||
               fh.has_flags != s_app.fhdr.has_flags) {
        s_app.frame_active = 0;
        reject(HDA_ERR_SEQUENCE, h->apid, h->seq_count);
        return;
    }
    s_app.frame_last_ms = s_app.now_ms;
    cells = (size_t)fh.cols * fh.nrows;
    off = (size_t)fh.cols * fh.row0;
    hda_msg_ranges_to_float(payload, fh.format, fh.range_scale, cells, s_app.range + off);
    if (fh.has_flags) {
        const uint8_t *fl = payload + cells * hda_msg_range_size(fh.format);
        for (k = 0; k < cells; k++) {
            s_app.flags[off + k] = fl[k];
        }
    }
    s_app.frame_next_row = (uint32_t)fh.row0 + fh.nrows;
    if (s_app.frame_next_row < fh.rows) {
        send_ack(h->apid, h->seq_count, HDA_OK, s_app.frame_next_row);
        return;
    }
    s_app.frame_active = 0;
    fr.number = s_app.fhdr.number;
    fr.time_s = s_app.fhdr.time_s;
    fr.cols = fh.cols;
    fr.rows = fh.rows;
    fr.range = s_app.range;
    fr.flags = fh.has_flags ? s_app.flags : NULL;
    fr.prior = s_app.fhdr.prior;
    memset(&res, 0, sizeof res);
    res.number = fr.number;
    res.pose = fr.prior;
    rc = hda_push_frame(&s_ctx, &fr, &res);
    w = body_writer();
    (void)hda_msg_encode_pose_tm(&w, (int32_t)rc, &res);
    send_tm(HDA_APID_POSE, w.n);
    send_ack(h->apid, h->seq_count, rc, s_ctx.frames);
}

static void cmd_finish(const hda_spp_hdr_t *h, size_t n)
{
    if (n != 0u) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
    send_ack(h->apid, h->seq_count, hda_finish_dem(&s_ctx), 0);
}

static void cmd_haa(const hda_spp_hdr_t *h, const uint8_t *b, size_t n)
{
    hda_haa_params_t p;
    hda_haa_result_t res;
    hda_wr_t w;
    int rc;
    if (hda_msg_decode_haa(b, n, &p) != HDA_OK) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
    memset(&res, 0, sizeof res);
    rc = hda_run_haa(&s_ctx, &p, &res);
    w = body_writer();
    (void)hda_msg_encode_sites(&w, (int32_t)rc, &res);
    send_tm(HDA_APID_SITES, w.n);
    send_ack(h->apid, h->seq_count, rc, res.n_sites);
}

static void cmd_load_dem(const hda_spp_hdr_t *h, const uint8_t *b, size_t n)
{
    hda_msg_load_dem_t lh;
    const uint8_t *data = NULL;
    size_t cells, off, k;
    int rc;
    if (hda_msg_decode_load_dem(b, n, &lh, &data) != HDA_OK) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
    if ((size_t)lh.rows * lh.cols > HDA_DEM_MAX_CELLS) {
        send_ack(h->apid, h->seq_count, HDA_ERR_GRID_SIZE, 0);
        return;
    }
    if (lh.row0 == 0u) {
        s_app.lhdr = lh;
        s_app.load_active = 1;
        s_app.load_next_row = 0;
    } else if (!s_app.load_active || lh.row0 != s_app.load_next_row || lh.rows != s_app.lhdr.rows ||
               lh.cols != s_app.lhdr.cols || lh.has_hits != s_app.lhdr.has_hits) {
        s_app.load_active = 0;
        reject(HDA_ERR_SEQUENCE, h->apid, h->seq_count);
        return;
    }
    cells = (size_t)lh.nrows * lh.cols;
    off = (size_t)lh.row0 * lh.cols;
    for (k = 0; k < cells; k++) {
        uint32_t u = hda_get_be32(data + 4u * k);
        float v;
        memcpy(&v, &u, sizeof v);
        s_app.load_dem[off + k] = v;
        if (lh.has_hits) {
            s_app.load_hits[off + k] = hda_get_be16(data + 4u * cells + 2u * k);
        }
    }
    s_app.load_next_row = (uint32_t)lh.row0 + lh.nrows;
    if (s_app.load_next_row < lh.rows) {
        send_ack(h->apid, h->seq_count, HDA_OK, s_app.load_next_row);
        return;
    }
    s_app.load_active = 0;
    rc = hda_load_dem(&s_ctx, s_app.load_dem, lh.has_hits ? s_app.load_hits : NULL, (size_t)lh.rows * lh.cols);
    send_ack(h->apid, h->seq_count, rc, 0);
}

/* One map tile into a MAP_TILE packet. */
static int send_tile(uint8_t map, uint16_t tile)
{
    const hda_grid_t *g = hda_get_grid(&s_ctx);
    hda_msg_map_tile_t th;
    hda_wr_t w;
    uint32_t elem = hda_msg_map_elem(map);
    uint32_t r0, nr, k, cells;
    const float *fmap = NULL;
    const uint16_t *cmap = NULL;
    const uint8_t *bmap = NULL;
    if (g == NULL) {
        return HDA_ERR_NOT_INIT;
    }
    switch (map) {
    case HDA_MAP_DEM: fmap = hda_dem(&s_ctx); break;
    case HDA_MAP_DEM_RAW: fmap = hda_dem_raw(&s_ctx); break;
    case HDA_MAP_CONF: cmap = hda_confidence(&s_ctx); break;
    case HDA_MAP_CLASS: bmap = hda_class_map(&s_ctx); break;
    case HDA_MAP_SAFE: bmap = hda_safe_map(&s_ctx); break;
    default: return HDA_ERR_RANGE;
    }
    if (fmap == NULL && cmap == NULL && bmap == NULL) {
        return HDA_ERR_NOT_INIT;
    }
    r0 = (uint32_t)tile * s_app.dl_rows_per_tile;
    if (r0 >= g->rows) {
        return HDA_ERR_RANGE;
    }
    nr = g->rows - r0;
    if (nr > s_app.dl_rows_per_tile) {
        nr = s_app.dl_rows_per_tile;
    }
    th.map = map;
    th.elem = (uint8_t)elem;
    th.tile = tile;
    th.n_tiles = s_app.dl_ntiles;
    th.rows = (uint16_t)g->rows;
    th.cols = (uint16_t)g->cols;
    th.row0 = (uint16_t)r0;
    th.nrows = (uint16_t)nr;
    w = body_writer();
    (void)hda_msg_encode_map_tile_hdr(&w, &th);
    cells = nr * g->cols;
    for (k = 0; k < cells; k++) {
        size_t idx = (size_t)r0 * g->cols + k;
        if (fmap != NULL) {
            hda_wr_f32(&w, fmap[idx]);
        } else if (cmap != NULL) {
            hda_wr_u16(&w, cmap[idx]);
        } else {
            hda_wr_u8(&w, bmap[idx]);
        }
    }
    if (w.err != 0) {
        return HDA_ERR_OVERFLOW;
    }
    send_tm(HDA_APID_MAP_TILE, w.n);
    return HDA_OK;
}

static void cmd_map_request(const hda_spp_hdr_t *h, const uint8_t *b, size_t n)
{
    hda_msg_map_req_t q;
    const hda_grid_t *g;
    uint32_t row_bytes, tb, rpt, nt;
    int rc;
    if (hda_msg_decode_map_req(b, n, &q) != HDA_OK) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
    g = hda_get_grid(&s_ctx);
    if (g == NULL) {
        send_ack(h->apid, h->seq_count, HDA_ERR_NOT_INIT, 0);
        return;
    }
    row_bytes = g->cols * hda_msg_map_elem(q.map);
    if (row_bytes == 0u || g->rows == 0u) { /* cannot happen for a decoded request on an initialised grid */
        send_ack(h->apid, h->seq_count, HDA_ERR_RANGE, 0);
        return;
    }
    tb = (q.tile_bytes == 0u) ? HDA_MAP_DEFAULT_TILE_BYTES : q.tile_bytes;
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
    nt = (g->rows + rpt - 1u) / rpt;
    s_app.dl_rows_per_tile = (uint16_t)rpt;
    s_app.dl_ntiles = (uint16_t)nt;
    if (q.tile == 0xFFFFu) {
        /* all tiles, streamed by hda_fsw_poll as the link drains, then the ACK */
        s_app.dl_active = 1;
        s_app.dl_map = q.map;
        s_app.dl_next = 0;
        s_app.dl_apid = h->apid;
        s_app.dl_seq = h->seq_count;
        return;
    }
    if (q.tile >= nt) {
        send_ack(h->apid, h->seq_count, HDA_ERR_RANGE, nt);
        return;
    }
    rc = send_tile(q.map, q.tile);
    send_ack(h->apid, h->seq_count, rc, nt);
}

static void cmd_status(const hda_spp_hdr_t *h, size_t n)
{
    hda_msg_status_t st;
    hda_wr_t w;
    if (n != 0u) {
        reject(HDA_ERR_MSG, h->apid, h->seq_count);
        return;
    }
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
    send_ack(h->apid, h->seq_count, HDA_OK, 0);
}

/* One whole packet from the deframer. */
static void on_packet(const uint8_t *p, size_t n)
{
    hda_spp_hdr_t h;
    const uint8_t *body = NULL;
    size_t blen = 0;
    int rc = hda_spp_decode(p, n, &h, &body, &blen);
    if (rc != HDA_OK) {
        if (n >= HDA_SPP_HDR_LEN) {
            reject(rc, h.apid, h.seq_count);
        } else {
            reject(rc, NO_HDR, NO_HDR);
        }
        return;
    }
    if (h.type != HDA_SPP_TYPE_TC) {
        reject(HDA_ERR_APID, h.apid, h.seq_count);
        return;
    }
    switch (h.apid) {
    case HDA_APID_CONFIGURE:
    case HDA_APID_RESET:
    case HDA_APID_FRAME:
    case HDA_APID_FINISH_DEM:
    case HDA_APID_RUN_HAA:
    case HDA_APID_LOAD_DEM:
    case HDA_APID_MAP_REQUEST:
    case HDA_APID_STATUS_REQUEST:
    case HDA_APID_SHUTDOWN:
        break;
    default:
        reject(HDA_ERR_APID, h.apid, h.seq_count);
        return;
    }
    if (s_app.have_tc_seq && h.seq_count != s_app.tc_seq_next) {
        s_app.cnt[HDA_CNT_SEQ_GAPS]++;
    }
    s_app.have_tc_seq = 1;
    s_app.tc_seq_next = (uint16_t)((h.seq_count + 1u) % HDA_SPP_SEQ_MOD);
    s_app.cnt[HDA_CNT_RX_PACKETS]++;
    switch (h.apid) {
    case HDA_APID_CONFIGURE: cmd_configure(&h, body, blen); break;
    case HDA_APID_RESET: cmd_reset(&h, blen); break;
    case HDA_APID_FRAME: cmd_frame(&h, body, blen); break;
    case HDA_APID_FINISH_DEM: cmd_finish(&h, blen); break;
    case HDA_APID_RUN_HAA: cmd_haa(&h, body, blen); break;
    case HDA_APID_LOAD_DEM: cmd_load_dem(&h, body, blen); break;
    case HDA_APID_MAP_REQUEST: cmd_map_request(&h, body, blen); break;
    case HDA_APID_STATUS_REQUEST: cmd_status(&h, blen); break;
    case HDA_APID_SHUTDOWN:
        if (blen != 0u) {
            reject(HDA_ERR_MSG, h.apid, h.seq_count);
            break;
        }
        send_ack(h.apid, h.seq_count, HDA_OK, 0);
        s_app.shutdown = 1;
        break;
    default: break;
    }
}

/* ------------------------------------------------------------ CAN side */
static int can_send(void *user, const hda_can_frame_t *f)
{
    char line[HDA_SLCAN_MAX_LINE + 1u];
    size_t n = 0;
    (void)user;
    if (hda_slcan_encode(f, line, sizeof line, &n) != HDA_OK) {
        return -1;
    }
    return s_app.out(s_app.user, (const uint8_t *)line, n);
}

static void slcan_command(const char *line)
{
    static const uint8_t ok[1] = { '\r' };
    static const uint8_t ver[6] = { 'V', '1', '0', '1', '3', '\r' };
    s_app.cnt[HDA_CNT_SLCAN_CMDS]++;
    if (line[0] == 'V') {
        (void)s_app.out(s_app.user, ver, sizeof ver);
    } else {
        (void)s_app.out(s_app.user, ok, sizeof ok);
    }
}

static void drive_can_tx(void)
{
    static uint8_t stage[HDA_SPP_MAX_PACKET];
    (void)hda_isotp_poll(&s_app.isotp, s_app.now_ms);
    if (!hda_isotp_tx_busy(&s_app.isotp) && s_app.txq_used > 0u) {
        size_t n = txq_get(stage, sizeof stage);
        if (n > 0u && hda_isotp_send(&s_app.isotp, stage, n, s_app.now_ms) == HDA_OK) {
            (void)hda_isotp_poll(&s_app.isotp, s_app.now_ms);
        }
    }
}

/* ------------------------------------------------------------ public */
void hda_fsw_cfg_default(hda_fsw_cfg_t *cfg)
{
    cfg->link = HDA_LINK_SERIAL;
    cfg->can_tc_id = HDA_CAN_ID_TC;
    cfg->can_tm_id = HDA_CAN_ID_TM;
    cfg->can_fd = 1;
    cfg->isotp_timeout_ms = 1000;
    cfg->byte_timeout_ms = 500;
    cfg->frame_timeout_ms = 5000;
}

int hda_fsw_init(const hda_fsw_cfg_t *cfg, hda_fsw_out_fn out, void *user, uint32_t now_ms)
{
    hda_isotp_cfg_t ic;
    if (cfg == NULL || out == NULL) {
        return HDA_ERR_NULL;
    }
    if (cfg->link != HDA_LINK_SERIAL && cfg->link != HDA_LINK_CAN) {
        return HDA_ERR_RANGE;
    }
    memset(&s_app, 0, sizeof s_app);
    s_app.cfg = *cfg;
    s_app.out = out;
    s_app.user = user;
    s_app.now_ms = now_ms;
    s_app.start_ms = now_ms;
    s_app.last_rx_ms = now_ms;
    hda_cobs_dec_init(&s_app.cobs, s_app.cobs_buf, sizeof s_app.cobs_buf);
    hda_slcan_dec_init(&s_app.slcan);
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
    if (data == NULL) {
        return;
    }
    s_app.now_ms = now_ms;
    if (n > 0u) {
        s_app.last_rx_ms = now_ms;
    }
    for (i = 0; i < n; i++) {
        int rc;
        s_app.cnt[HDA_CNT_RX_BYTES]++;
        if (s_app.cfg.link == HDA_LINK_SERIAL) {
            rc = hda_cobs_dec_byte(&s_app.cobs, data[i]);
            if (rc == 1) {
                on_packet(s_app.cobs.buf, s_app.cobs.len);
            } else if (rc < 0) {
                reject(rc, NO_HDR, NO_HDR);
            }
        } else {
            hda_can_frame_t f;
            rc = hda_slcan_dec_byte(&s_app.slcan, data[i], &f);
            if (rc == 1) {
                s_app.cnt[HDA_CNT_CAN_FRAMES]++;
                rc = hda_isotp_on_frame(&s_app.isotp, &f, now_ms);
                if (rc == 1) {
                    on_packet(s_app.isotp.rx_buf, s_app.isotp.rx_len);
                } else if (rc < 0) {
                    reject(rc, NO_HDR, NO_HDR);
                }
                drive_can_tx();
            } else if (rc == 2) {
                slcan_command(s_app.slcan.line);
            } else if (rc < 0) {
                reject(HDA_ERR_FRAMING, NO_HDR, NO_HDR);
            }
        }
    }
    hda_fsw_poll(now_ms);
}

void hda_fsw_poll(uint32_t now_ms)
{
    uint32_t quiet;
    s_app.now_ms = now_ms;
    quiet = now_ms - s_app.last_rx_ms;
    if (s_app.cfg.link == HDA_LINK_SERIAL) {
        if (hda_cobs_dec_busy(&s_app.cobs) && quiet >= s_app.cfg.byte_timeout_ms) {
            hda_cobs_dec_reset(&s_app.cobs);
            reject(HDA_ERR_TIMEOUT, NO_HDR, NO_HDR);
        }
    } else {
        if (hda_slcan_dec_busy(&s_app.slcan) && quiet >= s_app.cfg.byte_timeout_ms) {
            hda_slcan_dec_reset(&s_app.slcan);
            reject(HDA_ERR_TIMEOUT, NO_HDR, NO_HDR);
        }
        if (hda_isotp_poll(&s_app.isotp, now_ms) == HDA_ERR_TIMEOUT) {
            reject(HDA_ERR_TIMEOUT, NO_HDR, NO_HDR);
        }
    }
    if ((s_app.frame_active || s_app.load_active) && now_ms - s_app.frame_last_ms >= s_app.cfg.frame_timeout_ms &&
        quiet >= s_app.cfg.frame_timeout_ms) {
        s_app.frame_active = 0;
        s_app.load_active = 0;
        reject(HDA_ERR_TIMEOUT, HDA_APID_FRAME, NO_HDR);
    }
    /* Map downlink: one tile whenever the link can take it. Bounded by the tile count. */
    while (s_app.dl_active) {
        int rc;
        if (s_app.cfg.link == HDA_LINK_CAN && !txq_room(HDA_SPP_MAX_PACKET)) {
            break;
        }
        rc = send_tile(s_app.dl_map, s_app.dl_next);
        s_app.dl_next++;
        if (rc != HDA_OK || s_app.dl_next >= s_app.dl_ntiles) {
            s_app.dl_active = 0;
            send_ack(s_app.dl_apid, s_app.dl_seq, rc, s_app.dl_ntiles);
        }
        if (s_app.cfg.link == HDA_LINK_CAN) {
            drive_can_tx();
        }
    }
    if (s_app.cfg.link == HDA_LINK_CAN) {
        drive_can_tx();
    }
}

int hda_fsw_shutdown_requested(void) { return s_app.shutdown && !hda_fsw_tx_pending(); }

int hda_fsw_tx_pending(void)
{
    return s_app.dl_active || s_app.txq_used > 0u || hda_isotp_tx_busy(&s_app.isotp);
}

const uint32_t *hda_fsw_counters(void) { return s_app.cnt; }

hda_ctx_t *hda_fsw_ctx(void) { return &s_ctx; }
