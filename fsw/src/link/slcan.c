/* SLCAN line encoder and incremental line decoder. */
#include "hda/hda_status.h"
#include "link/slcan.h"

/* frame line command letters: [brs][ext] for FD, [rtr][ext] for classic */
static const char cmd_fd[2][2] = { { 'd', 'D' }, { 'b', 'B' } };
static const char cmd_classic[2][2] = { { 't', 'T' }, { 'r', 'R' } };
static const char hexd[16] = { '0', '1', '2', '3', '4', '5', '6', '7', '8', '9', 'A', 'B', 'C', 'D', 'E', 'F' };

static int hexval(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

static int parse_hex(const char *s, size_t n, uint32_t *v)
{
    size_t i;
    uint32_t x = 0;
    for (i = 0; i < n; i++) {
        int h = hexval(s[i]);
        if (h < 0) {
            return -1;
        }
        x = (x << 4) | (uint32_t)h;
    }
    *v = x;
    return 0;
}

int hda_slcan_encode(const hda_can_frame_t *f, char *out, size_t cap, size_t *out_len)
{
    size_t o = 0;
    size_t idn;
    size_t i;
    uint8_t dlc;
    char c;
    if (f == NULL || out == NULL || out_len == NULL) {
        return HDA_ERR_NULL;
    }
    if ((f->ext && f->id > HDA_CAN_EFF_MASK) || (!f->ext && f->id > HDA_CAN_SFF_MASK)) {
        return HDA_ERR_RANGE;
    }
    if (f->fd) {
        if (f->len > 64u || hda_can_fd_round(f->len) != f->len || f->rtr) {
            return HDA_ERR_RANGE;
        }
        dlc = hda_can_len_to_dlc(f->len);
        c = cmd_fd[f->brs != 0u][f->ext != 0u];
    } else {
        if (f->len > 8u) {
            return HDA_ERR_RANGE;
        }
        dlc = f->len;
        c = cmd_classic[f->rtr != 0u][f->ext != 0u];
    }
    idn = f->ext ? 8u : 3u;
    if (cap < 1u + idn + 1u + (f->rtr ? 0u : 2u * (size_t)f->len) + 1u) {
        return HDA_ERR_OVERFLOW;
    }
    out[o++] = c;
    for (i = 0; i < idn; i++) {
        out[o++] = hexd[(f->id >> (4u * (idn - 1u - i))) & 0xFu];
    }
    out[o++] = hexd[dlc & 0xFu];
    if (!f->rtr) {
        for (i = 0; i < f->len; i++) {
            out[o++] = hexd[f->data[i] >> 4];
            out[o++] = hexd[f->data[i] & 0xFu];
        }
    }
    out[o++] = '\r';
    *out_len = o;
    return HDA_OK;
}

int hda_slcan_decode_line(const char *line, size_t n, hda_can_frame_t *f)
{
    size_t idn, i, pos;
    uint32_t v;
    int fd = 0, brs = 0, ext = 0, rtr = 0;
    uint8_t len;
    if (line == NULL || f == NULL) {
        return HDA_ERR_NULL;
    }
    if (n == 0u) {
        return 2;
    }
    switch (line[0]) {
    case 't': break;
    case 'T': ext = 1; break;
    case 'r': rtr = 1; break;
    case 'R': rtr = 1; ext = 1; break;
    case 'd': fd = 1; break;
    case 'D': fd = 1; ext = 1; break;
    case 'b': fd = 1; brs = 1; break;
    case 'B': fd = 1; brs = 1; ext = 1; break;
    default: return 2;
    }
    idn = ext ? 8u : 3u;
    if (n < 1u + idn + 1u) {
        return HDA_ERR_FRAMING;
    }
    if (parse_hex(line + 1, idn, &v) != 0 || v > (ext ? HDA_CAN_EFF_MASK : HDA_CAN_SFF_MASK)) {
        return HDA_ERR_FRAMING;
    }
    f->id = v;
    if (parse_hex(line + 1 + idn, 1, &v) != 0) {
        return HDA_ERR_FRAMING;
    }
    if (!fd && v > 8u) {
        return HDA_ERR_FRAMING;
    }
    len = hda_can_dlc_to_len((uint8_t)v, fd);
    pos = 2u + idn;
    if (rtr) {
        if (n != pos) {
            return HDA_ERR_FRAMING;
        }
    } else if (n != pos + 2u * (size_t)len) {
        return HDA_ERR_FRAMING;
    }
    for (i = 0; i < (rtr ? 0u : (size_t)len); i++) {
        int hi = hexval(line[pos + 2u * i]);
        int lo = hexval(line[pos + 2u * i + 1u]);
        if (hi < 0 || lo < 0) {
            return HDA_ERR_FRAMING;
        }
        f->data[i] = (uint8_t)((hi << 4) | lo);
    }
    f->len = len;
    f->ext = (uint8_t)ext;
    f->fd = (uint8_t)fd;
    f->brs = (uint8_t)brs;
    f->rtr = (uint8_t)rtr;
    return 1;
}

void hda_slcan_dec_reset(hda_slcan_dec_t *d)
{
    d->len = 0;
    d->overflow = 0;
}

void hda_slcan_dec_init(hda_slcan_dec_t *d)
{
    hda_slcan_dec_reset(d);
    d->frames = 0;
    d->commands = 0;
    d->err_lines = 0;
}

int hda_slcan_dec_busy(const hda_slcan_dec_t *d) { return d->len != 0u || d->overflow != 0u; }

int hda_slcan_dec_byte(hda_slcan_dec_t *d, uint8_t b, hda_can_frame_t *f)
{
    int rc;
    if (b == (uint8_t)'\n' || b == 0x07u) {
        return 0;
    }
    if (b != (uint8_t)'\r') {
        if (d->len >= HDA_SLCAN_MAX_LINE) {
            d->overflow = 1;
        } else {
            d->line[d->len++] = (char)b;
        }
        return 0;
    }
    if (d->overflow) {
        hda_slcan_dec_reset(d);
        d->err_lines++;
        return HDA_ERR_FRAMING;
    }
    d->line[d->len] = '\0';
    rc = hda_slcan_decode_line(d->line, d->len, f);
    if (rc == 1) {
        d->frames++;
    } else if (rc == 2) {
        d->commands++; /* d->line stays NUL-terminated until the next byte */
    } else {
        d->err_lines++;
    }
    d->len = 0;
    return rc;
}
