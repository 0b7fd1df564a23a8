/* Common includes and helpers of the CMocka unit tests. */
#ifndef HDA_TEST_H
#define HDA_TEST_H


#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <math.h>
#include <string.h>
#include <cmocka.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define assert_near(a, b, tol) \
    do { \
        double a_ = (double)(a), b_ = (double)(b), t_ = (double)(tol); \
        if (!(fabs(a_ - b_) <= t_)) { \
            fail_msg("%s = %.12g, expected %s = %.12g within %.3g", #a, a_, #b, b_, t_); \
        } \
    } while (0)

#endif
