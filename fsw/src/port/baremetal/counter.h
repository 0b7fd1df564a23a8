/* Instruction and time counters of the Cortex-A53 (ARMv8-A PMUv3 and generic timer), read at EL1.
 *
 * Under qemu-system-aarch64 -icount shift=0 the virtual clock advances 1 ns per guest instruction, QEMU's
 * PMU cycle counter PMCCNTR_EL0 counts virtual nanoseconds at 1 GHz, and event 0x08 (INST_RETIRED) counts
 * the instructions retired: both equal the number of instructions executed. The port reports both
 * (PMCCNTR_EL0 is 64-bit, the event counter 32-bit), so the harness can check that one tick is one
 * instruction. On real silicon PMCCNTR_EL0 counts core cycles and INST_RETIRED instructions. */
#ifndef HDA_PORT_BAREMETAL_COUNTER_H
#define HDA_PORT_BAREMETAL_COUNTER_H

#include <stdint.h>

#define HDA_PMU_EVT_INST_RETIRED 0x08u

/** Enable the cycle counter and event counter 0 on INST_RETIRED, counting at EL1 and EL0, from zero. */
void hda_counter_init(void);

/** PMCCNTR_EL0 (64 bits), after an ISB so that earlier instructions are counted. */
static inline uint64_t hda_counter_cycles(void)
{
    uint64_t v;
    __asm__ __volatile__("isb\n\tmrs %0, pmccntr_el0" : "=r"(v) : : "memory");
    return v;
}

/** PMEVCNTR0_EL0: instructions retired, modulo 2^32. */
static inline uint32_t hda_counter_instr(void)
{
    uint64_t v;
    __asm__ __volatile__("isb\n\tmrs %0, pmevcntr0_el0" : "=r"(v) : : "memory");
    return (uint32_t)v;
}

/** Milliseconds from the generic timer (CNTVCT_EL0 / CNTFRQ_EL0), wrapping at 2^32. */
uint32_t hda_counter_ms(void);

#endif
