/* hda_fsw: the flight application on POSIX.
 *   hda_fsw --link serial:PATH   COBS-framed space packets on a tty / pty
 *   hda_fsw --link slcan:PATH    ISO-TP over CAN FD, frames as SLCAN lines on a tty / pty
 *   --parts N                    each frame and the DEM finish split over N threads (fsw/src/port/posix/parts.c)
 * One single-threaded loop: poll the line (10 ms), feed the bytes to the
 * application, drive its timeouts. Exits 0 after a SHUTDOWN telecommand, on
 * EOF / hang-up of the line, or on SIGTERM / SIGINT. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "app/fsw.h"
#include "port/posix/parts.h"
#include "port/posix/serial.h"

static volatile sig_atomic_t g_stop = 0;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static uint32_t now_ms(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)((uint64_t)ts.tv_sec * 1000u + (uint64_t)ts.tv_nsec / 1000000u);
}

static int out_fd(void *user, const uint8_t *data, size_t n)
{
    int fd = *(const int *)user;
    return hda_serial_write_all(fd, data, n);
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: hda_fsw --link serial:PATH | --link slcan:PATH [options]\n"
            "  --link serial:PATH   COBS + CCSDS space packets on the tty PATH (docs/icd.md)\n"
            "  --link slcan:PATH    SLCAN lines (CAN FD, ISO-TP) on the tty PATH\n"
            "  --baud N             set the tty rate (real serial ports; ignored by ptys)\n"
            "  --can-classic        classic CAN 8-byte frames instead of CAN FD 64-byte\n"
            "  --tc-id HEX --tm-id HEX   CAN identifiers (default 6A0 / 6A8)\n"
            "  --isotp-timeout MS   ISO-TP N_Bs / N_Cr timeout, 1..60000 ms (default 1000)\n"
            "  --parts N            split each frame and the DEM finish over N threads, 1..8 (default 1;\n"
            "                       docs/algorithms.md, Parts)\n"
            "  --quiet              no start-up line on stderr\n"
            "  --help               this text\n");
}

/* hda_fsw_cfg_t.push over the threads pool of --parts */
static int push_parts(void *user, hda_ctx_t *ctx, const hda_frame_t *frame, hda_frame_result_t *res)
{
    (void)ctx; /* the pool's context: hda_fsw_ctx() */
    return hda_parts_push((hda_parts_pool_t *)user, frame, res);
}

/* hda_fsw_cfg_t.finish over the same pool */
static int finish_parts(void *user, hda_ctx_t *ctx)
{
    (void)ctx; /* the pool's context: hda_fsw_ctx() */
    return hda_parts_finish((hda_parts_pool_t *)user);
}

int main(int argc, char **argv)
{
    static uint8_t buf[65536];
    static hda_parts_pool_t pool;
    unsigned long parts = 1u;
    hda_fsw_cfg_t cfg;
    const char *path = NULL;
    uint32_t baud = 0;
    int quiet = 0;
    int fd;
    int i;
    struct sigaction sa;

    hda_fsw_cfg_default(&cfg);
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--link") == 0 && i + 1 < argc) {
            const char *v = argv[++i];
            if (strncmp(v, "serial:", 7) == 0) {
                cfg.link = HDA_LINK_SERIAL;
                path = v + 7;
            } else if (strncmp(v, "slcan:", 6) == 0) {
                cfg.link = HDA_LINK_CAN;
                path = v + 6;
            } else {
                fprintf(stderr, "hda_fsw: unknown link '%s'\n", v);
                usage(stderr);
                return 2;
            }
        } else if (strcmp(argv[i], "--baud") == 0 && i + 1 < argc) {
            baud = (uint32_t)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--can-classic") == 0) {
            cfg.can_fd = 0;
        } else if (strcmp(argv[i], "--tc-id") == 0 && i + 1 < argc) {
            cfg.can_tc_id = (uint32_t)strtoul(argv[++i], NULL, 16);
        } else if (strcmp(argv[i], "--tm-id") == 0 && i + 1 < argc) {
            cfg.can_tm_id = (uint32_t)strtoul(argv[++i], NULL, 16);
        } else if (strcmp(argv[i], "--isotp-timeout") == 0 && i + 1 < argc) {
            unsigned long ms = strtoul(argv[++i], NULL, 10);
            if (ms < 1u || ms > 60000u) {
                fprintf(stderr, "hda_fsw: --isotp-timeout must be 1..60000 ms\n");
                return 2;
            }
            cfg.isotp_timeout_ms = (uint32_t)ms;
        } else if (strcmp(argv[i], "--parts") == 0 && i + 1 < argc) {
            parts = strtoul(argv[++i], NULL, 10);
            if (parts < 1u || parts > (unsigned long)HDA_MAX_PARTS) {
                fprintf(stderr, "hda_fsw: --parts must be 1..%d\n", HDA_MAX_PARTS);
                return 2;
            }
        } else if (strcmp(argv[i], "--quiet") == 0) {
            quiet = 1;
        } else {
            fprintf(stderr, "hda_fsw: unknown argument '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    if (path == NULL || path[0] == '\0') {
        usage(stderr);
        return 2;
    }
    fd = hda_serial_open(path, baud);
    if (fd < 0) {
        fprintf(stderr, "hda_fsw: cannot open %s: %s\n", path, strerror(errno));
        return 1;
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigemptyset(&sa.sa_mask);
    (void)sigaction(SIGTERM, &sa, NULL);
    (void)sigaction(SIGINT, &sa, NULL);
    sa.sa_handler = SIG_IGN;
    (void)sigaction(SIGPIPE, &sa, NULL);

    if (parts > 1u) {
        /* the pool works on the application's context, which hda_fsw_init and CONFIGURE keep in place */
        if (hda_parts_start(&pool, hda_fsw_ctx(), (uint32_t)parts) != HDA_OK) {
            fprintf(stderr, "hda_fsw: cannot start %lu threads\n", parts);
            hda_serial_close(fd);
            return 1;
        }
        cfg.push = push_parts;
        cfg.push_user = &pool;
        cfg.finish = finish_parts;
        cfg.finish_user = &pool;
    }
    if (hda_fsw_init(&cfg, out_fd, &fd, now_ms()) != 0) {
        fprintf(stderr, "hda_fsw: bad configuration\n");
        if (parts > 1u) {
            hda_parts_stop(&pool);
        }
        return 2;
    }
    if (!quiet) {
        fprintf(stderr, "hda_fsw: link %s on %s, context %lu bytes\n", cfg.link == HDA_LINK_SERIAL ? "serial" : "slcan",
                path, (unsigned long)sizeof(hda_ctx_t));
    }
    while (!g_stop && !hda_fsw_shutdown_requested()) {
        struct pollfd p;
        int rc;
        p.fd = fd;
        p.events = POLLIN;
        p.revents = 0;
        rc = poll(&p, 1, 10);
        if (rc < 0) {
            if (errno == EINTR) {
                continue;
            }
            break;
        }
        if (rc > 0 && (p.revents & POLLIN) != 0) {
            ssize_t n = read(fd, buf, sizeof buf);
            if (n > 0) {
                hda_fsw_rx(buf, (size_t)n, now_ms());
            } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
                break; /* EOF, or EIO when the other end of the pty closed */
            }
        } else if (rc > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
            break;
        }
        hda_fsw_poll(now_ms());
    }
    if (parts > 1u) {
        hda_parts_stop(&pool);
    }
    hda_serial_close(fd);
    return 0;
}
