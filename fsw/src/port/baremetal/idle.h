/* Idle wait of the bare-metal loop: WFI until the PL011 has a byte or a tick of at most max_ms passes.
 *
 * The GICv2 of the virt machine (distributor 0x08000000, CPU interface 0x08010000) is set to signal the
 * UART's receive interrupt (SPI 1, INTID 33) and the virtual timer (PPI 11, INTID 27) to the core. PSTATE.I
 * stays set: no handler ever runs; WFI wakes on a pending interrupt whatever the mask, and the loop then
 * polls. An idle core that spins starves the emulator's I/O thread of the host CPU (the receive FIFO is
 * refilled 16 bytes at a time), so waiting in WFI is what makes the link fast under emulation as well as
 * what a flight core does when it has nothing to do. */
#ifndef HDA_PORT_BAREMETAL_IDLE_H
#define HDA_PORT_BAREMETAL_IDLE_H

#include <stdint.h>

/** GIC distributor and CPU interface on, the UART receive and virtual timer interrupts enabled. */
void hda_idle_init(void);

/** Wait for a received byte or max_ms (1..1000) milliseconds, whichever comes first. */
void hda_idle_wait(uint32_t max_ms);

#endif
