/* Writes the seed corpora tests/fuzz/corpus/<target>/ (run by `make fuzz-corpus`;
 * the output is committed). Seeds are valid inputs of each target: the link
 * vectors of tests/vectors, every message encoded by the library's own
 * encoders, and record sequences of the application target that configure,
 * accumulate frames, finish, run the HAA and downlink maps. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz_hda.h"
#include "link/cobs.h"
#include "ground/msg_ground.h"
#include "link/msg.h"
#include "link/slcan.h"
#include "link/spp.h"
#include "../vectors/link_vectors.h"

static const char *root = "tests/fuzz/corpus";
static uint8_t buf[1u << 17];

static void put(const char *target, const char *name, const uint8_t *p, size_t n)
{
    char path[512];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", root, target);
    if (mkdir(path, 0755) != 0 && errno != EEXIST) {
        perror(path);
        exit(1);
    }
    snprintf(path, sizeof path, "%s/%s/%s", root, target, name);
    f = fopen(path, "wb");
    if (f == NULL || fwrite(p, 1, n, f) != n || fclose(f) != 0) {
        perror(path);
        exit(1);
    }
}

static size_t cat(size_t off, const uint8_t *p, size_t n)
{
    memcpy(buf + off, p, n);
    return off + n;
}

static void gen_cobs(void)
{
    size_t k;
    char name[32];
    for (k = 0; k < N_COBS_V; k++) {
        size_t n = 0;
        buf[n++] = 0xFF; /* largest buffer */
        n = cat(n, cobs_enc[k], cobs_enc_len[k]);
        buf[n++] = 0;
        n = cat(n, cobs_enc[k], cobs_enc_len[k]);
        snprintf(name, sizeof name, "vec%zu", k);
        put("cobs", name, buf, n);
    }
    buf[0] = 2; /* 9-byte buffer: overflow path */
    memcpy(buf + 1, cobs_e7, 40);
    put("cobs", "overflow", buf, 41);
}

static void gen_spp(void)
{
    size_t n = 0;
    put("spp", "tc_status", spp_pkt0, spp_pkt0_len);
    put("spp", "tm_ack", spp_pkt1, spp_pkt1_len);
    (void)hda_spp_encode(HDA_SPP_TYPE_TC, HDA_APID_FRAME, 77, cobs_d7, cobs_d7_len, buf, sizeof buf, &n);
    put("spp", "tc_600", buf, n);
}

static void gen_slcan(void)
{
    size_t k, n = 0;
    char name[32];
    for (k = 0; k < N_SLCAN_V; k++) {
        size_t m = strlen(slcan_vec[k].line);
        snprintf(name, sizeof name, "vec%zu", k);
        put("slcan", name, (const uint8_t *)slcan_vec[k].line, m);
        n = cat(n, (const uint8_t *)slcan_vec[k].line, m);
    }
    n = cat(n, (const uint8_t *)"O\rS8\rY5\rV\rr1238\rR1234567F0\r", 28);
    put("slcan", "all", buf, n);
}

/* isotp records: [flags] [dt] [len code] [data] */
static size_t isotp_rec(size_t n, uint8_t flags, uint8_t dt, const uint8_t *d, uint8_t len)
{
    buf[n++] = flags;
    buf[n++] = dt;
    buf[n++] = hda_can_len_to_dlc(len);
    return cat(n, d, len);
}

static void gen_isotp(void)
{
    uint8_t d[64];
    size_t n = 0, k;
    int fd;
    for (fd = 0; fd < 2; fd++) {
        uint8_t dl = fd ? 64u : 8u;
        uint32_t total = fd ? 300u : 40u, got;
        uint8_t sn = 1;
        n = 0;
        buf[n++] = fd ? 0x27u : 0x20u; /* FD 64 / classic, block size 2 */
        buf[n++] = 0x40;               /* 1 KiB receive buffer */
        buf[n++] = 3;                  /* send 111 bytes first: waits for a flow control */
        /* single frame */
        d[0] = 5;
        memcpy(d + 1, "hello", 5);
        n = isotp_rec(n, (uint8_t)(fd ? 4u : 0u), 1, d, 8);
        /* flow control for our transfer */
        d[0] = 0x30;
        d[1] = 0;
        d[2] = 0;
        n = isotp_rec(n, (uint8_t)((fd ? 4u : 0u) | 0x10u), 1, d, 8);
        /* first frame + consecutive frames */
        d[0] = (uint8_t)(0x10u | (total >> 8));
        d[1] = (uint8_t)total;
        for (k = 2; k < dl; k++) {
            d[k] = (uint8_t)k;
        }
        n = isotp_rec(n, (uint8_t)(fd ? 4u : 0u), 2, d, dl);
        for (got = dl - 2u; got < total; got += dl - 1u) {
            d[0] = (uint8_t)(0x20u | sn);
            sn = (uint8_t)((sn + 1u) & 15u);
            n = isotp_rec(n, (uint8_t)(fd ? 0x14u : 0x10u), 1, d, dl);
        }
        put("isotp", fd ? "fd_multi" : "classic_multi", buf, n);
    }
    /* escape first frame (> 4095 announced, overflow of the 1 KiB buffer) */
    n = 0;
    buf[n++] = 0x07;
    buf[n++] = 0xFF;
    buf[n++] = 0;
    memset(d, 0xAB, sizeof d);
    d[0] = 0x10;
    d[1] = 0;
    d[2] = 0;
    d[3] = 0;
    d[4] = 0x13;
    d[5] = 0x88;
    n = isotp_rec(n, 4, 1, d, 64);
    put("isotp", "escape_ff", buf, n);
}

static void gen_msg(void)
{
    hda_wr_t w;
    hda_config_t c = fz_small_config();
    hda_haa_params_t p;
    hda_frame_result_t fr;
    hda_haa_result_t hr;
    hda_msg_ack_t a = { HDA_APID_FRAME, 5, -41, 3 };
    hda_msg_reject_t j = { -80, 0x102, 9, 4 };
    hda_msg_map_req_t q = { HDA_MAP_CLASS, 0xFFFF, 0 };
    hda_msg_map_tile_t t = { HDA_MAP_CONF, 2, 0, 1, 2, 3, 0, 2 };
    hda_msg_load_dem_t l = { 2, 3, 0, 2, 1 };
    hda_msg_status_t s;
    hda_msg_frame_hdr_t h;
    uint32_t k;
#define EMIT(name) put("msg", name, buf, w.n)
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_config(&w, &c);
    EMIT("config");
    hda_haa_params_default(&p);
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_haa(&w, &p);
    EMIT("haa");
    memset(&fr, 0, sizeof fr);
    fr.pose = fz_nadir(1, 2, 3);
    fr.cov[0] = 1e-4;
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_pose_tm(&w, 0, &fr);
    EMIT("pose");
    memset(&hr, 0, sizeof hr);
    hr.n_sites = 2;
    hr.sites[1].score = 1.0;
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_sites(&w, 0, &hr);
    EMIT("sites");
    {
        hda_reanchor_t ra;
        memset(&ra, 0, sizeof ra);
        ra.status = HDA_REANCHOR_DONE;
        ra.reg_status = HDA_REG_CONVERGED;
        ra.number = 1u;
        ra.anchor_prior = fz_nadir(1, 2, 3);
        ra.anchor_map = fz_nadir(1.05, 2.0, 3.0);
        ra.offset_m = 0.05;
        hda_wr_init(&w, buf, sizeof buf);
        (void)hda_msg_encode_anchor(&w, &ra);
        EMIT("anchor");
    }
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_ack(&w, &a);
    EMIT("ack");
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_reject(&w, &j);
    EMIT("reject");
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_map_req(&w, &q);
    EMIT("map_req");
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_map_tile_hdr(&w, &t);
    for (k = 0; k < 2u * 3u * 2u; k++) {
        hda_wr_u8(&w, (uint8_t)k);
    }
    EMIT("map_tile");
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_load_dem_hdr(&w, &l);
    for (k = 0; k < 6u; k++) {
        hda_wr_f32(&w, 0.5f * (float)k);
    }
    for (k = 0; k < 6u; k++) {
        hda_wr_u16(&w, (uint16_t)k);
    }
    EMIT("load_dem");
    memset(&s, 0, sizeof s);
    s.n_counters = HDA_CNT_N;
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_status(&w, &s);
    EMIT("status");
    memset(&h, 0, sizeof h);
    h.number = 1;
    h.time_s = 0.1;
    h.cols = 4;
    h.rows = 2;
    h.nrows = 2;
    h.format = HDA_RANGE_U16;
    h.has_flags = 1;
    h.range_scale = 0.001;
    h.prior = fz_nadir(0, 0, 20);
    hda_wr_init(&w, buf, sizeof buf);
    (void)hda_msg_encode_frame_hdr(&w, &h);
    for (k = 0; k < 8u; k++) {
        hda_wr_u16(&w, (uint16_t)(20000u + k));
    }
    for (k = 0; k < 8u; k++) {
        hda_wr_u8(&w, (uint8_t)(k == 3u));
    }
    EMIT("frame");
#undef EMIT
}

static void gen_fsw(void)
{
    /* record kinds: 0 raw, 1 packet, 2 time, 3 fc, 4 config, 5 frame, 6 load dem, 7 haa, 8 map */
    static const uint8_t serial_map[] = { 0x00, 4, 0, 5, 0x03, 0, 0, 0, 0, 0, 0, 5, 0x05, 0, 0, 0, 0, 0, 0, 0, 0,
                                          1, 3, 0, 0, 7, 0, 8, 0, 0xFF, 0, 0, 1, 7, 0, 0 };
    static const uint8_t serial_load[] = { 0x00, 4, 0, 6, 0x27, 0x13, 7, 0, 8, 3, 0, 0x40, 0, 8, 2, 3, 0, 0 };
    static const uint8_t can_fd[] = { 0x01, 4, 0, 3, 0, 0, 5, 0x06, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 2, 0x10, 0,
                                      6, 0x0F, 0x21, 7, 0, 3, 0, 0, 8, 4, 0xFF, 0, 0, 3, 0, 0, 2, 0, 100 };
    static const uint8_t can_classic[] = { 0x03, 4, 0, 3, 0, 0, 6, 0x2F, 0x11, 7, 3, 3, 0, 0, 1, 7, 0, 0,
                                           3, 0, 0, 0, 6, 'O', '\r', 'V', '\r', 'C', '\r' };
    static const uint8_t timeouts[] = { 0x00, 0, 3, 0x05, 0x40, 0x41, 2, 0x27, 0x10, 4, 0, 5, 0x8F, 0, 0, 0, 0,
                                        0, 0, 0, 0, 7, 2, 0x13, 0x88, 1, 8, 0, 0 };
    /* no raw record (the one-answer oracle applies): load a DEM, download it, a RESET, one tile */
    static const uint8_t strict_serial[] = { 0x00, 4, 0, 6, 0x10, 0, 8, 0, 0xFF, 0x01, 0x00, 1, 1, 0, 4, 0, 0, 0, 0,
                                             8, 0, 3, 0x01, 0x00, 8, 3, 0xFF, 0, 0 };
    static const uint8_t strict_can[] = { 0x01, 4, 0, 6, 0x10, 0, 8, 0, 0xFF, 0x01, 0x00, 1, 1, 0, 4, 0, 0, 0, 0,
                                          8, 0, 3, 0x01, 0x00, 8, 3, 0xFF, 0, 0 };
    /* single-packet mode: a frame numbered 2^32 - 1 at 1e300 s; a time step; a RESET of mode 7 */
    static const uint8_t one_frame_serial[] = { 0x04, 0, 5, 0xFF, 0xFF, 0xFF, 0xFF, 198, 15, 0, 0, 0, 0, 0, 0, 0 };
    static const uint8_t one_frame_can[] = { 0x05, 1, 5, 0xFF, 0xFF, 0xFF, 0xFF, 198, 15, 0, 0, 0, 0, 0, 0, 0 };
    static const uint8_t one_time[] = { 0x04, 1, 2, 0x30, 0x00 };
    static const uint8_t one_reset[] = { 0x06, 0, 1, 1, 0, 4, 0, 0, 0, 7 };
    size_t n = 0;
    put("fsw", "strict_serial", strict_serial, sizeof strict_serial);
    put("fsw", "strict_can", strict_can, sizeof strict_can);
    put("fsw", "one_frame_serial", one_frame_serial, sizeof one_frame_serial);
    put("fsw", "one_frame_can", one_frame_can, sizeof one_frame_can);
    put("fsw", "one_time", one_time, sizeof one_time);
    put("fsw", "one_reset_classic", one_reset, sizeof one_reset);
    put("fsw", "serial_frames_haa_map", serial_map, sizeof serial_map);
    put("fsw", "serial_load_dem", serial_load, sizeof serial_load);
    put("fsw", "can_fd", can_fd, sizeof can_fd);
    put("fsw", "can_classic", can_classic, sizeof can_classic);
    put("fsw", "timeouts", timeouts, sizeof timeouts);
    /* a raw record carrying a real COBS-framed status request */
    buf[n++] = 0x00;
    buf[n++] = 0;
    {
        size_t m = 0;
        uint8_t e[32];
        (void)hda_cobs_encode(spp_pkt0, spp_pkt0_len, e, sizeof e, &m);
        buf[n++] = (uint8_t)(m + 1u);
        n = cat(n, e, m);
        buf[n++] = 0;
    }
    put("fsw", "raw_status", buf, n);
}

static void gen_hda_init(void)
{
    hda_config_t c = fz_small_config();
    hda_wr_t w;
    static const uint8_t perturbed[] = { 0x80, 2, 64, 10, 32, 17, 128, 21, 0, 7, 255, 0x3F, 0xF0, 0, 0, 0, 0, 0, 0 };
    static const uint8_t reg_off[] = { 0x80, 22, 0x80, 25, 0x81, 18, 0x80 };
    buf[0] = 0;
    hda_wr_init(&w, buf + 1, sizeof buf - 1u);
    (void)hda_msg_encode_config(&w, &c);
    put("hda_init", "config_msg", buf, w.n + 1u);
    put("hda_init", "perturbed", perturbed, sizeof perturbed);
    put("hda_init", "reg_off", reg_off, sizeof reg_off);
}

static void gen_hda_frame(void)
{
    size_t n = 0, f, k;
    for (f = 0; f < 4u; f++) {
        buf[n++] = 0; /* ctrl */
        for (k = 0; k < 7u; k++) {
            buf[n++] = (uint8_t)(f * 3u + k); /* pose offsets */
        }
        buf[n++] = (uint8_t)f; /* mode */
        for (k = 0; k < FZ_NC * FZ_NR; k++) {
            buf[n++] = (uint8_t)((k * 37u + f) % 7u);
        }
    }
    buf[0] = 1;
    {
        uint8_t *p = malloc(n + 1u);
        p[0] = 1; /* registration on */
        memcpy(p + 1, buf, n);
        put("hda_frame", "reg_4frames", p, n + 1u);
        p[0] = 2; /* registration off, flags */
        put("hda_frame", "noreg_flags", p, n + 1u);
        free(p);
    }
}

static void gen_hda_haa(void)
{
    size_t n = 0, k;
    uint8_t hdr[] = { 39, 39, 64, 0, 0 };
    n = cat(0, hdr, sizeof hdr);
    for (k = 0; k < 20u; k++) {
        buf[n++] = 64; /* every parameter at its nominal value */
    }
    buf[n++] = 0; /* n_sites selector: nominal */
    for (k = 0; k < 40u * 40u; k++) {
        buf[n++] = (uint8_t)((k * 131u) % 251u);
    }
    put("hda_haa", "plane_rocks", buf, n);
    buf[3] = 1;
    buf[4] = 1;
    put("hda_haa", "noise_lowconf", buf, n);
    buf[0] = 15;
    buf[1] = 31;
    buf[3] = 6;
    put("hda_haa", "nodata_row", buf, n);
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        root = argv[1];
    }
    if (mkdir(root, 0755) != 0 && errno != EEXIST) {
        perror(root);
        return 1;
    }
    gen_cobs();
    gen_spp();
    gen_slcan();
    gen_isotp();
    gen_msg();
    gen_fsw();
    gen_hda_init();
    gen_hda_frame();
    gen_hda_haa();
    return 0;
}
