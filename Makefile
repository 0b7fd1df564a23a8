# hda: flash lidar super-resolution and hazard avoidance flight software.
#
#   make                 library (libhda.a, libhda.so), flight app and unit tests
#   make test            set-up, every CMocka and pytest test
#   make demo            end-to-end lunar SIL run over the serial link
#   make check           nm / header / cppcheck checks of the flight library
#   make cross-test      unit tests on aarch64 and big-endian powerpc under qemu-user
#   make cross-arm       numeric core freestanding for arm-none-eabi (Cortex-R5)
#   make bench           timing benchmarks; make bench-instr: callgrind instruction counts
#
# Overrides: CROSS_COMPILE=aarch64-linux-gnu-, CC, CFLAGS (optimisation/debug),
# O=<build dir>, SAN=1 (AddressSanitizer + UBSan).

CROSS_COMPILE ?=
ifeq ($(origin CC),default)
CC := $(CROSS_COMPILE)gcc
endif
AR := $(CROSS_COMPILE)ar
NM := $(CROSS_COMPILE)nm

TARGET := $(if $(CROSS_COMPILE),$(patsubst %-,%,$(CROSS_COMPILE)),host)
O ?= build/$(TARGET)
B := $(O)

CFLAGS ?= -O2 -g
WARN := -std=c99 -pedantic -Wall -Wextra -Wshadow -Wconversion -Wcast-qual -Wundef \
        -Wmissing-prototypes -Wstrict-prototypes -Wpointer-arith -Wcast-align \
        -Wwrite-strings -Wswitch-default -Wvla -Werror
TEST_WARN := -std=c99 -Wall -Wextra -Wshadow -Wundef -Wvla -Werror -Wno-unused-parameter
BASEFLAGS := -ffp-contract=off -fno-strict-aliasing
ifeq ($(SAN),1)
SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
endif
ifeq ($(TARGET),host)
PIC := -fPIC
endif
INC := -Ifsw/include -Ifsw/src
ALL_CFLAGS := $(WARN) $(BASEFLAGS) $(PIC) $(CFLAGS) $(SANFLAGS) $(INC) $(EXTRA_CFLAGS)
DEPFLAGS = -MMD -MP

# Library: everything under fsw/src except the application and the OS port.
LIB_SRCS := $(sort $(shell find fsw/src -name '*.c' ! -path 'fsw/src/app/*' ! -path 'fsw/src/port/*'))
# Numeric core: the part that must build freestanding (no OS, no I/O).
CORE_SRCS := $(filter fsw/src/core/% fsw/src/sr/% fsw/src/haa/% fsw/src/hda.c,$(LIB_SRCS))
APP_SRCS := $(sort $(wildcard fsw/src/app/*.c fsw/src/port/posix/*.c))
TEST_SRCS := $(sort $(wildcard tests/unit/test_*.c))
BENCH_SRCS := $(sort $(wildcard bench/bench_*.c))
HEADERS := $(sort $(wildcard fsw/include/hda/*.h))

LIB_OBJS := $(LIB_SRCS:%.c=$(B)/obj/%.o)
APP_OBJS := $(APP_SRCS:%.c=$(B)/obj/%.o)
TEST_BINS := $(TEST_SRCS:tests/unit/%.c=$(B)/tests/%)
BENCH_BINS := $(BENCH_SRCS:bench/%.c=$(B)/bench/%)

LIBA := $(B)/libhda.a
LIBSO := $(B)/libhda.so
APP := $(B)/hda_fsw

# CMocka: the system one on the host, one built from Debian's source when crossing.
ifeq ($(TARGET),host)
CMOCKA_INC :=
CMOCKA_LIB := -lcmocka
TEST_LDFLAGS :=
else
CMOCKA_INC := -I$(B)/cmocka
CMOCKA_LIB := $(B)/cmocka/libcmocka.a
TEST_LDFLAGS := -static
endif

PY := .venv/bin/python

.PHONY: all lib app tests benches setup test unit-test pytest check cross-test cross-arm \
        bench bench-instr demo demo-gantry clean help
.DEFAULT_GOAL := all

all: lib app tests
lib: $(LIBA) $(if $(PIC),$(LIBSO))
app: $(if $(APP_SRCS),$(APP))
tests: $(TEST_BINS)
benches: $(BENCH_BINS)

help:
	@sed -n '3,14p' Makefile

$(B)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(LIBA): $(LIB_OBJS)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(LIBSO): $(LIB_OBJS)
	$(CC) -shared $(SANFLAGS) -o $@ $^ -lm

$(APP): $(APP_OBJS) $(LIBA)
	$(CC) $(SANFLAGS) -o $@ $(APP_OBJS) $(LIBA) -lm

$(B)/tests/%: tests/unit/%.c $(LIBA)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_WARN) $(BASEFLAGS) $(CFLAGS) $(SANFLAGS) $(INC) -Itests/unit $(CMOCKA_INC) $(DEPFLAGS) \
	    $< -o $@ $(TEST_LDFLAGS) $(LIBA) $(CMOCKA_LIB) -lm

$(B)/bench/%: bench/%.c $(LIBA)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_WARN) $(BASEFLAGS) -O2 -g $(INC) -Ibench $< -o $@ $(LIBA) -lm

-include $(shell find $(B) -name '*.d' 2>/dev/null)

# ---------------------------------------------------------------- tests
setup:
	@scripts/setup.sh

test: setup
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory unit-test pytest

unit-test: $(TEST_BINS)
	@scripts/run-unit-tests.sh $(if $(RUNNER),--runner "$(RUNNER)") $(TEST_BINS)

pytest: lib app
	@$(PY) -m pytest -q tests/python $(PYTEST_ARGS)

# ---------------------------------------------------------------- checks
check: lib
	@scripts/check.sh $(LIBA) "$(CORE_SRCS)" $(HEADERS)

# ---------------------------------------------------------------- cross
cross-test:
	@scripts/cross-setup.sh aarch64-linux-gnu- build/aarch64-linux-gnu
	@$(MAKE) --no-print-directory CROSS_COMPILE=aarch64-linux-gnu- tests
	@$(MAKE) --no-print-directory CROSS_COMPILE=aarch64-linux-gnu- unit-test RUNNER="qemu-aarch64"
	@scripts/cross-setup.sh powerpc-linux-gnu- build/powerpc-linux-gnu
	@$(MAKE) --no-print-directory CROSS_COMPILE=powerpc-linux-gnu- tests
	@$(MAKE) --no-print-directory CROSS_COMPILE=powerpc-linux-gnu- unit-test RUNNER="qemu-ppc"

ARM_FLAGS := -mcpu=cortex-r5 -mfpu=vfpv3-d16 -mfloat-abi=hard -ffreestanding
cross-arm:
	@command -v arm-none-eabi-gcc >/dev/null || { echo "cross-arm: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc-arm-none-eabi libnewlib-arm-none-eabi >/dev/null; }
	@$(MAKE) --no-print-directory CROSS_COMPILE=arm-none-eabi- O=build/arm-none-eabi \
	    LIB_SRCS="$(CORE_SRCS)" EXTRA_CFLAGS="$(ARM_FLAGS)" build/arm-none-eabi/libhda.a
	@arm-none-eabi-size -t build/arm-none-eabi/libhda.a | tail -1

# ---------------------------------------------------------------- benches
bench: benches
	@for b in $(BENCH_BINS); do $$b || exit 1; done

bench-instr: benches
	@scripts/bench-instr.sh $(BENCH_BINS)

# ---------------------------------------------------------------- demo
demo: setup all
	@$(PY) -m sil demo --kind lunar --link serial --out out/demo-lunar

demo-gantry: setup all
	@$(PY) -m sil demo --kind gantry --link serial --out out/demo-gantry

clean:
	rm -rf build out
