/* Polled PL011 UART driver: see pl011.h. Register map from the PL011 Technical Reference Manual
 * (ARM DDI 0183). */
#include "port/baremetal/pl011.h"

#define UART_DR 0x000u   /* data; bits 11:8 receive error flags */
#define UART_RSR 0x004u  /* receive status / error clear */
#define UART_FR 0x018u   /* flags */
#define UART_IBRD 0x024u /* integer baud divisor */
#define UART_FBRD 0x028u /* fractional baud divisor */
#define UART_LCRH 0x02Cu /* line control */
#define UART_CR 0x030u   /* control */
#define UART_IMSC 0x038u /* interrupt mask set/clear */
#define UART_ICR 0x044u  /* interrupt clear */

#define IMSC_RXIM (1u << 4) /* receive */
#define IMSC_RTIM (1u << 6) /* receive timeout */
#define FR_RXFE (1u << 4) /* receive FIFO empty */
#define FR_TXFF (1u << 5) /* transmit FIFO full */
#define DR_ERR_MASK 0xF00u
#define LCRH_FEN (1u << 4)
#define LCRH_WLEN8 (3u << 5)
#define CR_UARTEN (1u << 0)
#define CR_TXE (1u << 8)
#define CR_RXE (1u << 9)

static uint32_t s_rx_errors;

static volatile uint32_t *reg(uint32_t off) { return (volatile uint32_t *)(uintptr_t)(HDA_PL011_BASE + off); }

void hda_pl011_init(void)
{
    *reg(UART_CR) = 0u; /* disable while configuring */
    *reg(UART_IMSC) = 0u;
    *reg(UART_ICR) = 0x7FFu;
    *reg(UART_RSR) = 0u;
    *reg(UART_IBRD) = 13u; /* 24 MHz / (16 x 115200) = 13.02 */
    *reg(UART_FBRD) = 1u;
    *reg(UART_LCRH) = LCRH_WLEN8 | LCRH_FEN;
    *reg(UART_CR) = CR_UARTEN | CR_TXE | CR_RXE;
    s_rx_errors = 0u;
}

size_t hda_pl011_read(uint8_t *buf, size_t cap)
{
    size_t n = 0, pass;
    if (buf == NULL) {
        return 0;
    }
    for (pass = 0; pass < cap && (*reg(UART_FR) & FR_RXFE) == 0u; pass++) {
        uint32_t d = *reg(UART_DR);
        if ((d & DR_ERR_MASK) != 0u) {
            s_rx_errors++;
            *reg(UART_RSR) = 0u;
            continue; /* a bad byte takes a pass too: at most cap FIFO entries per call */
        }
        buf[n++] = (uint8_t)(d & 0xFFu);
    }
    return n;
}

int hda_pl011_write(const uint8_t *data, size_t n)
{
    size_t i;
    if (data == NULL) {
        return -1;
    }
    for (i = 0; i < n; i++) {
        uint32_t spin = 0;
        while ((*reg(UART_FR) & FR_TXFF) != 0u) {
            if (++spin >= HDA_PL011_TX_SPIN_MAX) {
                return -1;
            }
        }
        *reg(UART_DR) = data[i];
    }
    return 0;
}

void hda_pl011_puts(const char *s)
{
    size_t n = 0;
    if (s == NULL) {
        return;
    }
    while (n < 256u && s[n] != '\0') {
        n++;
    }
    (void)hda_pl011_write((const uint8_t *)s, n);
}

int hda_pl011_rx_ready(void) { return (*reg(UART_FR) & FR_RXFE) == 0u; }

void hda_pl011_enable_rx_irq(void) { *reg(UART_IMSC) = IMSC_RXIM | IMSC_RTIM; }

uint32_t hda_pl011_rx_errors(void) { return s_rx_errors; }
