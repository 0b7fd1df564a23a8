/* libm probe (issue 18): the double functions the library calls, on the same pseudo-random arguments,
 * printed as IEEE bit patterns, so that picolibc's results on the bare-metal image (make pil-libm) can be
 * compared with glibc's on the host bit for bit (scripts/pil-libm.sh). One line per evaluation:
 * "name x y result" in hex. Built as a host program (main) and as a bare-metal image (hda_bm_main, with
 * the port's start-up and PL011: -DHDA_BAREMETAL). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#ifdef HDA_BAREMETAL
#include "port/baremetal/pl011.h"
void hda_bm_main(void);
void bm_exception(uint64_t vector);
void bm_exception(uint64_t vector) { (void)vector; hda_pl011_puts("exception\n"); }
static void out(const char *s) { hda_pl011_puts(s); }
#else
#include <stdio.h>
static void out(const char *s) { (void)fputs(s, stdout); }
#endif

#define N_PER_FUNC 4000u

static uint64_t s_state = 0x9E3779B97F4A7C15u;

static double uniform(double lo, double hi)
{
    s_state ^= s_state << 13;
    s_state ^= s_state >> 7;
    s_state ^= s_state << 17;
    return lo + (hi - lo) * ((double)(s_state >> 11) * (1.0 / 9007199254740992.0));
}

static void hex64(char *p, double v)
{
    static const char dg[16] = { '0', '1', '2', '3', '4', '5', '6', '7', '8', '9', 'a', 'b', 'c', 'd', 'e', 'f' };
    uint64_t u;
    int k;
    memcpy(&u, &v, sizeof u);
    for (k = 0; k < 16; k++) {
        p[k] = dg[(u >> (60 - 4 * k)) & 0xFu];
    }
}

static void line(const char *name, double x, double y, double r)
{
    char s[64];
    size_t n = 0;
    while (n < 8u && name[n] != '\0') {
        s[n] = name[n];
        n++;
    }
    s[n++] = ' ';
    hex64(s + n, x);
    n += 16u;
    s[n++] = ' ';
    hex64(s + n, y);
    n += 16u;
    s[n++] = ' ';
    hex64(s + n, r);
    n += 16u;
    s[n++] = '\n';
    s[n] = '\0';
    out(s);
}

static void probe(void)
{
    uint32_t i;
    for (i = 0; i < N_PER_FUNC; i++) {
        /* registration's rotation updates are milliradians; the general range for the rest */
        const double th = (i % 2u) ? uniform(-0.05, 0.05) : uniform(-3.14159, 3.14159);
        const double vy = uniform(0.0, 0.05), vx = uniform(0.99, 1.0);
        const double e = uniform(-40.0, 0.0);
        const double b = uniform(0.01, 10.0), p = uniform(-2.0, 2.0);
        const double lx = uniform(1e-6, 1.0);
        const double a = uniform(0.0, 1.0);
        line("sin", th, 0.0, sin(th));
        line("cos", th, 0.0, cos(th));
        line("atan2", vy, vx, atan2(vy, vx));
        line("exp", e, 0.0, exp(e));
        line("pow", b, p, pow(b, p));
        line("log", lx, 0.0, log(lx));
        line("tan", th, 0.0, tan(th));
        line("atan", a, 0.0, atan(a));
        line("sqrt", b, 0.0, sqrt(b));
    }
    out("end\n");
}

#ifdef HDA_BAREMETAL
void hda_bm_main(void)
{
    hda_pl011_init();
    probe();
}
#else
int main(void)
{
    probe();
    return 0;
}
#endif
