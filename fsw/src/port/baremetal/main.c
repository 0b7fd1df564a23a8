/* hda_fsw on bare metal (qemu-system-aarch64 -M virt -cpu cortex-a53): the same application loop as
 * fsw/src/port/posix/main.c over a polled PL011 UART instead of a tty. The serial link only (COBS + space
 * packets, docs/icd.md); the default application configuration. One single-threaded loop: read what the
 * receive FIFO holds, feed it to the application, drive its timeouts from the generic timer; with nothing
 * received, wait in WFI for a byte or 10 ms (idle.h), as the POSIX loop waits in poll(). Returns to
 * start.S (which powers the machine off through PSCI) after a SHUTDOWN telecommand. */
#include <stdint.h>

#include "app/fsw.h"
#include "port/baremetal/counter.h"
#include "port/baremetal/idle.h"
#include "port/baremetal/pl011.h"

void hda_bm_main(void);
void bm_exception(uint64_t vector);

static int out_uart(void *user, const uint8_t *data, size_t n)
{
    (void)user;
    return hda_pl011_write(data, n);
}

static void put_hex(uint64_t v)
{
    static const char digits[16] = { '0', '1', '2', '3', '4', '5', '6', '7',
                                     '8', '9', 'a', 'b', 'c', 'd', 'e', 'f' };
    char s[19];
    int k;
    s[0] = '0';
    s[1] = 'x';
    for (k = 0; k < 16; k++) {
        s[2 + k] = digits[(v >> (60 - 4 * k)) & 0xFu];
    }
    s[18] = '\0';
    hda_pl011_puts(s);
}

/* Called by the vector table (start.S) on any exception: nothing in the application takes one, so this is
 * a fault. The report goes out as text on the link (the harness sees a broken stream and the exit). */
void bm_exception(uint64_t vector)
{
    uint64_t esr, elr, far;
    __asm__ __volatile__("mrs %0, esr_el1" : "=r"(esr));
    __asm__ __volatile__("mrs %0, elr_el1" : "=r"(elr));
    __asm__ __volatile__("mrs %0, far_el1" : "=r"(far));
    hda_pl011_puts("\nhda_fsw: exception vector ");
    put_hex(vector);
    hda_pl011_puts(" esr ");
    put_hex(esr);
    hda_pl011_puts(" elr ");
    put_hex(elr);
    hda_pl011_puts(" far ");
    put_hex(far);
    hda_pl011_puts("\n");
}

void hda_bm_main(void)
{
    static uint8_t buf[4096];
    hda_fsw_cfg_t cfg;
    hda_pl011_init();
    hda_counter_init();
    hda_idle_init();
    hda_fsw_cfg_default(&cfg);
    if (hda_fsw_init(&cfg, out_uart, NULL, hda_counter_ms()) != 0) {
        hda_pl011_puts("hda_fsw: bad configuration\n");
        return;
    }
    while (!hda_fsw_shutdown_requested()) {
        size_t n = hda_pl011_read(buf, sizeof buf);
        if (n > 0u) {
            hda_fsw_rx(buf, n, hda_counter_ms());
        } else {
            hda_fsw_poll(hda_counter_ms());
            hda_idle_wait(10u); /* the POSIX loop's 10 ms poll */
        }
    }
}
