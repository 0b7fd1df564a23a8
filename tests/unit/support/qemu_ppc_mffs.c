/*
 * Test-support shim for 32-bit PowerPC under qemu-user 7.2 (make cross-test).
 *
 * glibc's libm (2.36) saves and sets the rounding mode with the ISA 3.0
 * forms of mffs (mffscrni, mffscrn, mffsl, mffsce), relying on the
 * architecture rule that processors before POWER9 execute them as a plain
 * mffs. qemu-ppc 7.2 implements no 32-bit CPU with ISA 3.0 and raises an
 * illegal-instruction signal instead, so sin(), exp() ... cannot run under it.
 * This handler performs what such a processor does (FRT <- FPSCR) plus the
 * rounding-mode and enable effects of the new forms, and resumes after the
 * instruction. It is linked into the powerpc-linux-gnu unit-test programs
 * only; the flight library is untouched.
 */
#define _GNU_SOURCE 1
#if defined(__powerpc__) && !defined(__powerpc64__)
#include <signal.h>
#include <stdint.h>
#include <string.h>
#include <ucontext.h>

#define PPC_PT_NIP 32

static void mffs_emulate(int sig, siginfo_t *si, void *ctx)
{
    ucontext_t *uc = (ucontext_t *)ctx;
    mcontext_t *mc = uc->uc_mcontext.uc_regs;
    uint32_t insn = *(const uint32_t *)(uintptr_t)mc->gregs[PPC_PT_NIP];
    uint32_t frt = (insn >> 21) & 31u, sub = (insn >> 16) & 31u;
    union { double d; uint64_t u; } fs, out;
    (void)si;
    if ((insn & 0xFC0007FEu) != 0xFC00048Eu) { /* not an mffs form: a real illegal instruction */
        struct sigaction dfl;
        memset(&dfl, 0, sizeof dfl);
        dfl.sa_handler = SIG_DFL;
        (void)sigaction(sig, &dfl, NULL);
        return;
    }
    fs.d = mc->fpregs.fpscr;
    out.u = 0xFFF8000000000000ull | (fs.u & 0xFFFFFFFFull);
    switch (sub) {
    case 22u: { /* mffscrn: RN <- FRB[62:63] */
        union { double d; uint64_t u; } b;
        b.d = mc->fpregs.fpregs[(insn >> 11) & 31u];
        fs.u = (fs.u & ~3ull) | (b.u & 3ull);
        break;
    }
    case 23u: /* mffscrni: RN <- immediate */
        fs.u = (fs.u & ~3ull) | ((insn >> 11) & 3ull);
        break;
    case 1u: /* mffsce: clear the exception enables */
        fs.u &= ~0xF8ull;
        break;
    default: /* mffs, mffsl and the decimal forms: read only */
        break;
    }
    mc->fpregs.fpregs[frt] = out.d;
    mc->fpregs.fpscr = fs.d;
    mc->gregs[PPC_PT_NIP] += 4u;
}

/* CMocka installs its own SIGILL handler around every test (signal()); the
 * test programs are linked with -Wl,--wrap=signal so that it keeps this one. */
typedef void (*hda_sighandler_t)(int);
hda_sighandler_t __real_signal(int sig, hda_sighandler_t h);
hda_sighandler_t __wrap_signal(int sig, hda_sighandler_t h);
hda_sighandler_t __wrap_signal(int sig, hda_sighandler_t h)
{
    if (sig == SIGILL) {
        return SIG_DFL;
    }
    return __real_signal(sig, h);
}

__attribute__((constructor)) static void mffs_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = mffs_emulate;
    sa.sa_flags = SA_SIGINFO;
    sigemptyset(&sa.sa_mask);
    (void)sigaction(SIGILL, &sa, NULL);
}
#else
typedef int hda_qemu_ppc_mffs_unused_t;
#endif
