/* Polled PL011 UART driver (ARM PrimeCell UART, qemu-system-aarch64 -M virt: 0x09000000, 24 MHz
 * UARTCLK). Polled: the application loop reads the receive FIFO until it is empty and writes by waiting for
 * room in the transmit FIFO, each wait bounded. The receive interrupt only wakes an idle core (idle.h). */
#ifndef HDA_PORT_BAREMETAL_PL011_H
#define HDA_PORT_BAREMETAL_PL011_H

#include <stddef.h>
#include <stdint.h>

#define HDA_PL011_BASE 0x09000000u

/** Spins on a full transmit FIFO before a byte is given up (the write then fails). */
#ifndef HDA_PL011_TX_SPIN_MAX
#define HDA_PL011_TX_SPIN_MAX 10000000u
#endif

/** 8N1, FIFOs on, receive and transmit enabled, interrupts masked (115200 baud divisors; QEMU ignores the
 * rate). Turning the FIFOs on empties them: a byte received before this call (QEMU holds one while the FIFOs
 * are off) is lost; the serial link's sender starts every packet with a 0x00 delimiter (docs/icd.md 3.1),
 * so the loss of that byte costs nothing. */
void hda_pl011_init(void);

/** Bytes waiting in the receive FIFO, at most cap, into buf; returns how many (0: none). Bytes received
 * with a framing, parity, break or overrun error are dropped and counted. */
size_t hda_pl011_read(uint8_t *buf, size_t cap);

/** Write n bytes; returns 0, or -1 when the transmit FIFO stayed full for HDA_PL011_TX_SPIN_MAX polls. */
int hda_pl011_write(const uint8_t *data, size_t n);

/** Write a NUL-terminated string (diagnostics before the link protocol runs, or after a fault). */
void hda_pl011_puts(const char *s);

/** 1 when the receive FIFO holds a byte. */
int hda_pl011_rx_ready(void);

/** Unmask the receive and receive-timeout interrupts (for WFI wake-up, fsw/src/port/baremetal/idle.h). */
void hda_pl011_enable_rx_irq(void);

/** Receive errors seen (framing, parity, break, overrun). */
uint32_t hda_pl011_rx_errors(void);

#endif
