/* hda_fsw bare-metal image for qemu-system-aarch64 -M virt (RAM from 0x40000000; -m 256M or more).
 * Everything is in RAM (QEMU loads the ELF segments there): no copy of .data from ROM at start-up.
 * QEMU places its device tree after the image's last loaded byte, which is past .stack. */
ENTRY(_start)

MEMORY
{
    ram (rwx) : ORIGIN = 0x40000000, LENGTH = 256M
}

PHDRS
{
    text PT_LOAD;
    data PT_LOAD;
    tls PT_TLS;
}

SECTIONS
{
    .text : {
        KEEP(*(.text.start))
        *(.text .text.*)
    } >ram :text

    .rodata : ALIGN(16) {
        *(.rodata .rodata.*)
    } >ram :text

    .data : ALIGN(16) {
        *(.data .data.*)
    } >ram :data

    /* thread-local block (picolibc errno): .tdata then .tbss, with the thread pointer max(16, align)
     * bytes before it (AArch64 TLS variant 1, local-exec) */
    .tdata : ALIGN(16) {
        __tls_base = .;
        *(.tdata .tdata.*)
    } >ram :data :tls
    .tbss : {
        *(.tbss .tbss.*)
    } >ram :data :tls
    __tls_tp = __tls_base - MAX(16, MAX(ALIGNOF(.tdata), ALIGNOF(.tbss)));
    /* room for .tbss (the linker gives it no address space of its own); zeroed by start.S */
    __tbss_start = __tls_base + SIZEOF(.tdata);
    __tbss_end = __tbss_start + SIZEOF(.tbss);
    . = __tbss_end;

    .bss (NOLOAD) : ALIGN(16) {
        __bss_start = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(16);
        __bss_end = .;
    } >ram :data

    .stack (NOLOAD) : ALIGN(16) {
        . = . + 1M;
        __stack_top = .;
    } >ram :data

    /DISCARD/ : { *(.note.* .comment .eh_frame .eh_frame_hdr) }
}
