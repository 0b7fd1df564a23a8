/* hda_fsw bare-metal start-up for qemu-system-aarch64 -M virt -cpu cortex-a53.
 *
 * QEMU loads the ELF image (fsw/src/port/baremetal/link.ld) into RAM at 0x40000000 and enters _start at
 * EL1, MMU off, one core. Before C runs this code:
 *   1. checks that it runs at EL1 (anything else: power off);
 *   2. sets the stack (top of the image's .stack section) and the exception vectors;
 *   3. enables FP/SIMD at EL1 (CPACR_EL1.FPEN = 0b11): the library is floating point throughout;
 *   4. builds nothing at run time: the identity map is the static 4-entry level-1 table below (1 GiB blocks:
 *      0-1 GiB device memory (flash, GIC, PL011), 1-4 GiB normal write-back memory (RAM)) and turns the MMU
 *      and the caches on. Normal memory matters beyond speed: with the MMU off every data access is
 *      Device-nGnRnE, where an unaligned access (which memcpy and the compiler emit) faults;
 *   5. zeroes .bss (the application's static state and the library context: about 65 MB) and .tbss;
 *   6. points TPIDR_EL0 at the thread-local block (picolibc's errno is _Thread_local, local-exec model:
 *      variable = TPIDR_EL0 + max(16, TLS alignment) + offset, AArch64 TLS variant 1);
 *   7. calls hda_bm_main(); when it returns (SHUTDOWN executed) powers the machine off through PSCI.
 * No loop here is unbounded except the final halt. */

        .equ    PSCI_SYSTEM_OFF, 0x84000008

        /* level-1 block descriptors: AttrIndx[4:2], SH[9:8], AF[10], PXN[53], UXN[54] */
        .equ    BLK_DEVICE, 0x0060000000000401     /* attr 0 (Device-nGnRnE), AF, never executable */
        .equ    BLK_NORMAL, 0x0000000000000705     /* attr 1 (Normal WB), inner shareable, AF */
        .equ    MAIR_VALUE, 0xFF00                 /* attr 0 = 0x00 device, attr 1 = 0xFF normal write-back */
        /* TCR_EL1: T0SZ = 32 (4 GiB, walk starts at level 1), IRGN0 = ORGN0 = WB, SH0 = inner, TG0 = 4 KiB,
         * EPD1 = 1 (no upper half), IPS = 32 bits */
        .equ    TCR_VALUE, 0x803520

        .section .text.start, "ax"
        .global _start
        .type   _start, %function
_start:
        mrs     x0, CurrentEL
        ubfx    x0, x0, #2, #2
        cmp     x0, #1
        b.ne    bm_power_off

        ldr     x0, =__stack_top
        mov     sp, x0
        adr     x0, bm_vectors
        msr     vbar_el1, x0

        mov     x0, #(3 << 20)
        msr     cpacr_el1, x0
        isb

        ldr     x0, =MAIR_VALUE
        msr     mair_el1, x0
        ldr     x0, =TCR_VALUE
        msr     tcr_el1, x0
        adr     x0, bm_l1_table
        msr     ttbr0_el1, x0
        isb
        tlbi    vmalle1
        dsb     sy
        isb
        mrs     x0, sctlr_el1
        orr     x0, x0, #(1 << 0)        /* M: MMU on */
        bic     x0, x0, #(1 << 1)        /* A: no alignment check */
        orr     x0, x0, #(1 << 2)        /* C: data cache */
        orr     x0, x0, #(1 << 12)       /* I: instruction cache */
        msr     sctlr_el1, x0
        isb

        /* .bss: 16-byte aligned at both ends by the linker script */
        ldr     x0, =__bss_start
        ldr     x1, =__bss_end
1:      cmp     x0, x1
        b.hs    2f
        stp     xzr, xzr, [x0], #16
        b       1b
2:      /* .tbss (errno): a few bytes, any alignment */
        ldr     x0, =__tbss_start
        ldr     x1, =__tbss_end
3:      cmp     x0, x1
        b.hs    4f
        strb    wzr, [x0], #1
        b       3b
4:
        ldr     x0, =__tls_tp
        msr     tpidr_el0, x0

        bl      hda_bm_main
        b       bm_power_off
        .size   _start, . - _start

        .global bm_power_off
        .type   bm_power_off, %function
bm_power_off:
        ldr     w0, =PSCI_SYSTEM_OFF
        hvc     #0                       /* QEMU virt without EL2/EL3 firmware: PSCI through HVC */
5:      wfi
        b       5b
        .size   bm_power_off, . - bm_power_off

        /* Exception vectors: 16 entries of 128 bytes; each passes its index to bm_exception (C), which
         * reports the syndrome on the UART and powers off. Nothing in the application takes exceptions. */
        .balign 2048
bm_vectors:
        .set    vec_index, 0
        .rept   16
        .balign 128
        mov     x0, #vec_index
        bl      bm_exception
        b       bm_power_off
        .set    vec_index, vec_index + 1
        .endr

        .section .rodata.bm_l1_table, "a"
        .balign 4096
bm_l1_table:
        .quad   0x00000000 | BLK_DEVICE
        .quad   0x40000000 | BLK_NORMAL
        .quad   0x80000000 | BLK_NORMAL
        .quad   0xC0000000 | BLK_NORMAL
