/* ISO-TP segmentation and reassembly. */
#include <string.h>

#include "hda/hda_status.h"
#include "link/isotp.h"

#define PCI_SF 0x0u
#define PCI_FF 0x1u
#define PCI_CF 0x2u
#define PCI_FC 0x3u
#define FS_CTS 0u
#define FS_WAIT 1u
#define FS_OVFL 2u
#define MAX_WAIT_FRAMES 64u

static int time_reached(uint32_t now, uint32_t deadline) { return (int32_t)(now - deadline) >= 0; }

int hda_isotp_init(hda_isotp_t *t, const hda_isotp_cfg_t *cfg, uint8_t *rx_buf, size_t rx_cap, uint8_t *tx_buf,
                   size_t tx_cap, hda_can_send_fn send, void *user)
{
    if (t == NULL || cfg == NULL || rx_buf == NULL || tx_buf == NULL || send == NULL) {
        return HDA_ERR_NULL;
    }
    if (cfg->frame_len < 8u || cfg->frame_len > 64u || (!cfg->fd && cfg->frame_len != 8u) ||
        hda_can_fd_round(cfg->frame_len) != cfg->frame_len || cfg->timeout_ms == 0u || cfg->st_min > 127u ||
        cfg->rx_id == cfg->tx_id) {
        return HDA_ERR_RANGE;
    }
    memset(t, 0, sizeof *t);
    t->cfg = *cfg;
    t->rx_buf = rx_buf;
    t->rx_cap = rx_cap;
    t->tx_buf = tx_buf;
    t->tx_cap = tx_cap;
    t->send = send;
    t->user = user;
    return HDA_OK;
}

int hda_isotp_rx_busy(const hda_isotp_t *t) { return t->rx_active != 0u; }
int hda_isotp_tx_busy(const hda_isotp_t *t) { return t->tx_state != HDA_ISOTP_TX_IDLE; }

/* Pad to the frame length rule: classic frames to 8, FD frames to the next valid length. */
static int emit(hda_isotp_t *t, hda_can_frame_t *f, uint8_t used)
{
    uint8_t target = t->cfg.fd ? hda_can_fd_round(used) : 8u;
    uint8_t i;
    for (i = used; i < target; i++) {
        f->data[i] = HDA_ISOTP_PAD;
    }
    f->len = target;
    f->id = t->cfg.tx_id;
    f->ext = t->cfg.ext;
    f->fd = t->cfg.fd;
    f->brs = (uint8_t)(t->cfg.fd && t->cfg.brs);
    f->rtr = 0;
    return t->send(t->user, f) == 0 ? HDA_OK : HDA_ERR_IO;
}

static int send_fc(hda_isotp_t *t, uint8_t fs)
{
    hda_can_frame_t f;
    f.data[0] = (uint8_t)((PCI_FC << 4) | fs);
    f.data[1] = t->cfg.block_size;
    f.data[2] = t->cfg.st_min;
    return emit(t, &f, 3);
}

static void rx_abort(hda_isotp_t *t)
{
    t->rx_active = 0;
    t->rx_discard = 1;
    t->rx_got = 0;
    t->rx_len = 0;
}

static int on_fc(hda_isotp_t *t, const hda_can_frame_t *f, uint32_t now_ms)
{
    uint8_t fs = (uint8_t)(f->data[0] & 0xFu);
    uint8_t st;
    if (t->tx_state != HDA_ISOTP_TX_WAIT_FC || f->len < 3u) {
        t->err_framing++;
        return HDA_ERR_FRAMING;
    }
    if (fs == FS_CTS) {
        st = f->data[2];
        t->tx_bs = f->data[1];
        t->tx_bs_left = t->tx_bs;
        /* 0..127 ms; 0xF1..0xF9 are 100..900 us: one clock tick of 1 ms. */
        t->tx_stmin_ms = (st <= 127u) ? st : ((st >= 0xF1u && st <= 0xF9u) ? 1u : 127u);
        t->tx_next_ms = now_ms;
        t->tx_state = HDA_ISOTP_TX_SENDING;
        t->tx_wait_frames = 0;
        return 0;
    }
    if (fs == FS_WAIT) {
        if (++t->tx_wait_frames > MAX_WAIT_FRAMES) {
            t->tx_state = HDA_ISOTP_TX_IDLE;
            t->err_tx++;
            return HDA_ERR_TIMEOUT;
        }
        t->tx_deadline = now_ms + t->cfg.timeout_ms;
        return 0;
    }
    /* overflow or reserved status: abort */
    t->tx_state = HDA_ISOTP_TX_IDLE;
    t->err_tx++;
    return (fs == FS_OVFL) ? HDA_ERR_OVERFLOW : HDA_ERR_FRAMING;
}

int hda_isotp_on_frame(hda_isotp_t *t, const hda_can_frame_t *f, uint32_t now_ms)
{
    uint8_t pci;
    size_t n, off, take;
    if (t == NULL || f == NULL) {
        return HDA_ERR_NULL;
    }
    if (f->id != t->cfg.rx_id || f->ext != t->cfg.ext || f->rtr || f->len == 0u) {
        return 0;
    }
    pci = (uint8_t)(f->data[0] >> 4);
    switch (pci) {
    case PCI_SF: {
        int interrupted = t->rx_active != 0u;
        n = f->data[0] & 0xFu;
        off = 1;
        if (n == 0u) {
            /* escape single frame (CAN FD, DL > 8) */
            if (f->len <= 8u) {
                t->err_framing++;
                return HDA_ERR_FRAMING;
            }
            n = f->data[1];
            off = 2;
        }
        if (n == 0u || n + off > f->len) {
            t->err_framing++;
            return HDA_ERR_FRAMING;
        }
        if (n > t->rx_cap) {
            t->err_overflow++;
            return HDA_ERR_OVERFLOW;
        }
        if (interrupted) {
            t->err_framing++; /* counted; the new message is served */
            t->rx_restarts++;
        }
        memcpy(t->rx_buf, f->data + off, n);
        t->rx_active = 0;
        t->rx_discard = 0;
        t->rx_len = n;
        t->rx_got = n;
        t->rx_msgs++;
        return 1;
    }
    case PCI_FF: {
        if (f->len < 8u) {
            t->err_framing++;
            return HDA_ERR_FRAMING;
        }
        if (t->rx_active) {
            t->err_framing++; /* interrupted by a new first frame: restart */
            t->rx_restarts++;
            rx_abort(t);
        }
        n = ((size_t)(f->data[0] & 0xFu) << 8) | f->data[1];
        off = 2;
        if (n == 0u) {
            n = ((size_t)f->data[2] << 24) | ((size_t)f->data[3] << 16) | ((size_t)f->data[4] << 8) | f->data[5];
            off = 6;
        }
        if (n <= (size_t)f->len - off) {
            t->err_framing++; /* a first frame must not hold the whole message */
            return HDA_ERR_FRAMING;
        }
        t->rx_discard = 0;
        if (n > t->rx_cap) {
            t->err_overflow++;
            t->rx_discard = 1;
            (void)send_fc(t, FS_OVFL);
            return HDA_ERR_OVERFLOW;
        }
        take = (size_t)f->len - off;
        memcpy(t->rx_buf, f->data + off, take);
        t->rx_len = n;
        t->rx_got = take;
        t->rx_sn = 1;
        t->rx_active = 1;
        t->rx_bs_left = t->cfg.block_size;
        t->rx_deadline = now_ms + t->cfg.timeout_ms;
        (void)send_fc(t, FS_CTS);
        return 0;
    }
    case PCI_CF: {
        if (!t->rx_active && t->rx_discard) {
            t->ignored_cf++;
            return 0;
        }
        if (!t->rx_active) {
            t->err_framing++;
            return HDA_ERR_FRAMING;
        }
        if ((f->data[0] & 0xFu) != t->rx_sn) {
            t->err_sequence++;
            rx_abort(t);
            return HDA_ERR_SEQUENCE;
        }
        t->rx_sn = (uint8_t)((t->rx_sn + 1u) & 0xFu);
        take = (size_t)f->len - 1u;
        if (take > t->rx_len - t->rx_got) {
            take = t->rx_len - t->rx_got;
        }
        memcpy(t->rx_buf + t->rx_got, f->data + 1, take);
        t->rx_got += take;
        t->rx_deadline = now_ms + t->cfg.timeout_ms;
        if (t->rx_got >= t->rx_len) {
            t->rx_active = 0;
            t->rx_msgs++;
            return 1;
        }
        if (t->cfg.block_size != 0u) {
            if (--t->rx_bs_left == 0u) {
                t->rx_bs_left = t->cfg.block_size;
                (void)send_fc(t, FS_CTS);
            }
        }
        return 0;
    }
    case PCI_FC:
        return on_fc(t, f, now_ms);
    default:
        t->err_framing++;
        return HDA_ERR_FRAMING;
    }
}

int hda_isotp_send(hda_isotp_t *t, const uint8_t *data, size_t n, uint32_t now_ms)
{
    hda_can_frame_t f;
    size_t dl;
    size_t take;
    int rc;
    if (t == NULL || (data == NULL && n > 0u)) {
        return HDA_ERR_NULL;
    }
    if (t->tx_state != HDA_ISOTP_TX_IDLE) {
        return HDA_ERR_STATE;
    }
    if (n == 0u || n > t->tx_cap || n > 0xFFFFFFFFu) {
        return HDA_ERR_LENGTH;
    }
    dl = t->cfg.frame_len;
    if (n <= 7u) {
        f.data[0] = (uint8_t)n;
        memcpy(f.data + 1, data, n);
        rc = emit(t, &f, (uint8_t)(n + 1u));
        if (rc == HDA_OK) {
            t->tx_msgs++;
        }
        return rc;
    }
    if (dl > 8u && n <= dl - 2u) {
        f.data[0] = 0;
        f.data[1] = (uint8_t)n;
        memcpy(f.data + 2, data, n);
        rc = emit(t, &f, (uint8_t)(n + 2u));
        if (rc == HDA_OK) {
            t->tx_msgs++;
        }
        return rc;
    }
    memmove(t->tx_buf, data, n);
    t->tx_len = n;
    if (n <= 4095u) {
        f.data[0] = (uint8_t)(0x10u | (n >> 8));
        f.data[1] = (uint8_t)n;
        take = dl - 2u;
        memcpy(f.data + 2, data, take);
    } else {
        f.data[0] = 0x10u;
        f.data[1] = 0;
        f.data[2] = (uint8_t)(n >> 24);
        f.data[3] = (uint8_t)(n >> 16);
        f.data[4] = (uint8_t)(n >> 8);
        f.data[5] = (uint8_t)n;
        take = dl - 6u;
        memcpy(f.data + 6, data, take);
    }
    rc = emit(t, &f, (uint8_t)dl);
    if (rc != HDA_OK) {
        t->err_tx++;
        return rc;
    }
    t->tx_off = take;
    t->tx_sn = 1;
    t->tx_state = HDA_ISOTP_TX_WAIT_FC;
    t->tx_deadline = now_ms + t->cfg.timeout_ms;
    return HDA_OK;
}

int hda_isotp_poll(hda_isotp_t *t, uint32_t now_ms)
{
    int rc = HDA_OK;
    size_t guard;
    if (t == NULL) {
        return HDA_ERR_NULL;
    }
    if (t->rx_active && time_reached(now_ms, t->rx_deadline)) {
        t->err_timeout++;
        rx_abort(t);
        rc = HDA_ERR_TIMEOUT;
    }
    if (t->tx_state == HDA_ISOTP_TX_WAIT_FC && time_reached(now_ms, t->tx_deadline)) {
        t->err_timeout++;
        t->tx_timeouts++;
        t->tx_state = HDA_ISOTP_TX_IDLE;
        rc = HDA_ERR_TIMEOUT;
    }
    /* Bounded: at most one message worth of consecutive frames per call. */
    for (guard = 0; guard <= t->tx_cap && t->tx_state == HDA_ISOTP_TX_SENDING; guard++) {
        hda_can_frame_t f;
        size_t take = (size_t)t->cfg.frame_len - 1u;
        if (t->tx_stmin_ms != 0u && !time_reached(now_ms, t->tx_next_ms)) {
            break;
        }
        if (take > t->tx_len - t->tx_off) {
            take = t->tx_len - t->tx_off;
        }
        f.data[0] = (uint8_t)(0x20u | t->tx_sn);
        memcpy(f.data + 1, t->tx_buf + t->tx_off, take);
        if (emit(t, &f, (uint8_t)(take + 1u)) != HDA_OK) {
            t->err_tx++;
            t->tx_state = HDA_ISOTP_TX_IDLE;
            break;
        }
        t->tx_off += take;
        t->tx_sn = (uint8_t)((t->tx_sn + 1u) & 0xFu);
        t->tx_next_ms = now_ms + t->tx_stmin_ms;
        if (t->tx_off >= t->tx_len) {
            t->tx_state = HDA_ISOTP_TX_IDLE;
            t->tx_msgs++;
            break;
        }
        if (t->tx_bs != 0u && --t->tx_bs_left == 0u) {
            t->tx_state = HDA_ISOTP_TX_WAIT_FC;
            t->tx_deadline = now_ms + t->cfg.timeout_ms;
            break;
        }
        if (t->tx_stmin_ms != 0u) {
            break;
        }
    }
    return rc;
}
