/* Idle wait: see idle.h. GICv2 registers from the ARM Generic Interrupt Controller Architecture
 * Specification (IHI 0048B); the PL011's interrupt mask from its TRM. */
#include "port/baremetal/idle.h"

#include "port/baremetal/pl011.h"

#define GICD_BASE 0x08000000u
#define GICC_BASE 0x08010000u
#define GICD_CTLR 0x000u
#define GICD_ISENABLER(n) (0x100u + 4u * (n))
#define GICD_IPRIORITYR(n) (0x400u + 4u * (n)) /* INTIDs 4n .. 4n+3 */
#define GICD_ITARGETSR(n) (0x800u + 4u * (n))
#define GICC_CTLR 0x000u
#define GICC_PMR 0x004u

#define INTID_VTIMER 27u /* PPI 11 */
#define INTID_UART0 33u  /* SPI 1 */
#define PRIO 0xA0u

#define CNTV_CTL_ENABLE 1u

static volatile uint32_t *gicd(uint32_t off) { return (volatile uint32_t *)(uintptr_t)(GICD_BASE + off); }
static volatile uint32_t *gicc(uint32_t off) { return (volatile uint32_t *)(uintptr_t)(GICC_BASE + off); }

static uint64_t s_ticks_per_ms = 1u;

void hda_idle_init(void)
{
    uint64_t frq;
    *gicd(GICD_CTLR) = 0u;
    *gicd(GICD_IPRIORITYR(INTID_VTIMER / 4u)) = PRIO << (8u * (INTID_VTIMER % 4u));
    *gicd(GICD_IPRIORITYR(INTID_UART0 / 4u)) = PRIO << (8u * (INTID_UART0 % 4u));
    *gicd(GICD_ITARGETSR(INTID_UART0 / 4u)) = 1u << (8u * (INTID_UART0 % 4u)); /* core 0 */
    *gicd(GICD_ISENABLER(INTID_VTIMER / 32u)) = 1u << (INTID_VTIMER % 32u);
    *gicd(GICD_ISENABLER(INTID_UART0 / 32u)) = 1u << (INTID_UART0 % 32u);
    *gicd(GICD_CTLR) = 1u;
    *gicc(GICC_PMR) = 0xFFu;
    *gicc(GICC_CTLR) = 1u;
    hda_pl011_enable_rx_irq();
    __asm__ __volatile__("mrs %0, cntfrq_el0" : "=r"(frq));
    s_ticks_per_ms = (frq >= 1000u) ? frq / 1000u : 1u;
}

void hda_idle_wait(uint32_t max_ms)
{
    uint64_t now, cval, ctl;
    if (max_ms < 1u) {
        max_ms = 1u;
    } else if (max_ms > 1000u) {
        max_ms = 1000u;
    }
    __asm__ __volatile__("isb\n\tmrs %0, cntvct_el0" : "=r"(now) : : "memory");
    cval = now + (uint64_t)max_ms * s_ticks_per_ms;
    ctl = CNTV_CTL_ENABLE;
    __asm__ __volatile__("msr cntv_cval_el0, %0\n\tmsr cntv_ctl_el0, %1\n\tisb" : : "r"(cval), "r"(ctl) : "memory");
    /* level-triggered: a byte that arrives after this test keeps the interrupt pending, and WFI returns */
    if (!hda_pl011_rx_ready()) {
        __asm__ __volatile__("dsb sy\n\twfi" : : : "memory");
    }
    ctl = 0u;
    __asm__ __volatile__("msr cntv_ctl_el0, %0\n\tisb" : : "r"(ctl) : "memory");
}
