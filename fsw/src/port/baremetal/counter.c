/* PMU and generic timer set-up and the millisecond clock: see counter.h. */
#include "port/baremetal/counter.h"

#define PMCR_E (1u << 0) /* enable */
#define PMCR_P (1u << 1) /* reset event counters */
#define PMCR_C (1u << 2) /* reset cycle counter */
#define PMCR_LC (1u << 6) /* 64-bit cycle counter overflow */
#define PMCNTEN_C (1u << 31)
#define PMCNTEN_P0 (1u << 0)

static uint64_t s_ticks_per_ms = 1u;

void hda_counter_init(void)
{
    uint64_t frq;
    uint64_t v;
    /* PMCCFILTR_EL0 = 0 and PMEVTYPER0_EL0 filter bits 0: count at EL1 and EL0 */
    v = 0u;
    __asm__ __volatile__("msr pmccfiltr_el0, %0" : : "r"(v));
    v = HDA_PMU_EVT_INST_RETIRED;
    __asm__ __volatile__("msr pmevtyper0_el0, %0" : : "r"(v));
    v = PMCR_E | PMCR_P | PMCR_C | PMCR_LC;
    __asm__ __volatile__("msr pmcr_el0, %0" : : "r"(v));
    v = PMCNTEN_C | PMCNTEN_P0;
    __asm__ __volatile__("msr pmcntenset_el0, %0\n\tisb" : : "r"(v));
    __asm__ __volatile__("mrs %0, cntfrq_el0" : "=r"(frq));
    s_ticks_per_ms = (frq >= 1000u) ? frq / 1000u : 1u;
}

uint32_t hda_counter_ms(void)
{
    uint64_t c;
    __asm__ __volatile__("isb\n\tmrs %0, cntvct_el0" : "=r"(c) : : "memory");
    return (uint32_t)(c / s_ticks_per_ms);
}
