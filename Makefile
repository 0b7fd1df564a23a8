# hda: flash lidar super-resolution and hazard avoidance flight software.
#
#   make                 library (libhda.a, libhda.so), flight app and unit tests
#   make test            set-up, every CMocka and pytest test
#   make demo            end-to-end lunar SIL run over the serial link
#   make compare-outputs demo, demo-gantry and a campaign against the recorded reference outputs
#   make check           nm / header / cppcheck checks of the flight library, the SIL import rule
#   make cross-test      unit tests on aarch64 and big-endian powerpc under qemu-user
#   make cross-arm       numeric core freestanding for arm-none-eabi (Cortex-R5)
#   make pil / demo-pil  bare-metal image for qemu-system-aarch64 / the lunar demo through it (PIL)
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
ifeq ($(SAN),1)
O ?= build/san
endif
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
# The RAD750 is a PowerPC 750 (no fsqrt/fsel): build and emulate exactly that core.
# qemu-ppc 7.2 rejects the ISA 3.0 mffs forms glibc's libm uses (a POWER9-era
# encoding that older cores execute as mffs): the test programs carry a shim.
ifeq ($(TARGET),powerpc-linux-gnu)
BASEFLAGS += -mcpu=750
TEST_SUPPORT := tests/unit/support/qemu_ppc_mffs.c
TEST_SUPPORT_LDFLAGS := -Wl,--wrap=signal
endif
INC := -Ifsw/include -Ifsw/src
ALL_CFLAGS := $(WARN) $(BASEFLAGS) $(PIC) $(CFLAGS) $(SANFLAGS) $(INC) $(EXTRA_CFLAGS)
DEPFLAGS = -MMD -MP

# Library: everything under fsw/src except the application, the OS port and the ground side.
LIB_SRCS := $(sort $(shell find fsw/src -name '*.c' ! -path 'fsw/src/app/*' ! -path 'fsw/src/port/*' \
                ! -path 'fsw/src/ground/*'))
# Ground/test library: the codecs only the ground needs (telecommand encoders, telemetry decoders).
# The unit tests and fuzz harnesses link it; hda_fsw and libhda.so (sil's ctypes binding calls
# no message codec) do not.
GROUND_SRCS := $(sort $(wildcard fsw/src/ground/*.c))
# Numeric core: the part that must build freestanding (no OS, no I/O).
CORE_SRCS := $(filter fsw/src/core/% fsw/src/sr/% fsw/src/haa/% fsw/src/hda.c,$(LIB_SRCS))
# The POSIX threads driver of a frame split over parts (hda_push_work): hda_fsw --parts N, and the tests
# and benches that run frames on several threads.
PARTS_SRC := fsw/src/port/posix/parts.c
APP_SRCS := $(sort $(wildcard fsw/src/app/*.c fsw/src/port/posix/*.c))
TEST_SRCS := $(sort $(wildcard tests/unit/test_*.c))
BENCH_SRCS := $(sort $(wildcard bench/bench_*.c))
HEADERS := $(sort $(wildcard fsw/include/hda/*.h))

LIB_OBJS := $(LIB_SRCS:%.c=$(B)/obj/%.o)
GROUND_OBJS := $(GROUND_SRCS:%.c=$(B)/obj/%.o)
APP_OBJS := $(APP_SRCS:%.c=$(B)/obj/%.o)
TEST_BINS := $(TEST_SRCS:tests/unit/%.c=$(B)/tests/%)
BENCH_BINS := $(BENCH_SRCS:bench/%.c=$(B)/bench/%)

LIBA := $(B)/libhda.a
LIBG := $(B)/libhda_ground.a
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
        bench bench-instr demo demo-gantry compare compare-outputs check-sil clean help
.DEFAULT_GOAL := all

all: lib app tests
lib: $(LIBA) $(LIBG) $(if $(PIC),$(LIBSO))
app: $(if $(APP_SRCS),$(APP))
tests: $(TEST_BINS)
benches: $(BENCH_BINS)

help:
	@sed -n '3,15p' Makefile

$(B)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(LIBA): $(LIB_OBJS)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(LIBG): $(GROUND_OBJS)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(LIBSO): $(LIB_OBJS)
	$(CC) -shared $(SANFLAGS) -o $@ $^ -lm

$(APP): $(APP_OBJS) $(LIBA)
	$(CC) $(SANFLAGS) -o $@ $(APP_OBJS) $(LIBA) -lm -pthread

TEST_EXTRA_test_parts := $(PARTS_SRC)
BENCH_EXTRA_bench_replay := $(PARTS_SRC)
$(B)/tests/test_parts: $(PARTS_SRC)
$(B)/bench/bench_replay: $(PARTS_SRC)

$(B)/tests/%: tests/unit/%.c $(LIBG) $(LIBA)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_WARN) $(BASEFLAGS) $(CFLAGS) $(SANFLAGS) $(INC) -Itests/unit $(CMOCKA_INC) $(DEPFLAGS) \
	    $< $(TEST_EXTRA_$*) $(TEST_SUPPORT) -o $@ $(TEST_LDFLAGS) $(TEST_SUPPORT_LDFLAGS) $(LIBG) $(LIBA) $(CMOCKA_LIB) -lm -pthread

$(B)/bench/%: bench/%.c $(LIBA)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_WARN) $(BASEFLAGS) -O2 -g $(INC) -Ibench $< $(BENCH_EXTRA_$*) -o $@ $(LIBA) -lm -pthread $(BENCH_LDFLAGS)

-include $(shell find $(B) -name '*.d' 2>/dev/null)

# ---------------------------------------------------------------- tests
setup:
	@scripts/setup.sh

test: setup
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory unit-test fuzz-replay pytest

unit-test: $(TEST_BINS)
	@scripts/run-unit-tests.sh $(if $(RUNNER),--runner "$(RUNNER)") $(TEST_BINS)

pytest: lib app
	@$(PYTEST_ENV) $(PY) -m pytest -q tests/python $(PYTEST_ARGS)

# ThreadSanitizer on the frame split over threads: test_parts (2-4 POSIX threads against one part) with
# the library built -fsanitize=thread; any data race between the parts fails it (TSAN_OPTIONS halt_on_error)
TSAN_DIR := build/tsan
TSAN_LIB_SRCS := $(filter-out fsw/src/ground/%,$(LIB_SRCS))
tsan: $(TSAN_DIR)/test_parts
	@TSAN_OPTIONS=halt_on_error=1 $(TSAN_DIR)/test_parts
$(TSAN_DIR)/test_parts: tests/unit/test_parts.c $(PARTS_SRC) $(TSAN_LIB_SRCS) $(HEADERS)
	@mkdir -p $(dir $@)
	$(CC) -std=c99 -O1 -g -fsanitize=thread -ffp-contract=off $(INC) -Itests/unit $(CMOCKA_INC) \
	    tests/unit/test_parts.c $(PARTS_SRC) $(TSAN_LIB_SRCS) -o $@ $(CMOCKA_LIB) -lm -pthread

# ---------------------------------------------------------------- checks
check: lib app check-sil
	@scripts/check.sh $(LIBA) "$(CORE_SRCS)" $(HEADERS)
	@scripts/check-ground.sh $(LIBA) $(LIBG) $(APP)

# the SIL harness's import rule (issue 17): sil.sim < sil.score, sil.flight < the commands; no private-name
# and no function-local imports (scripts/check_sil_imports.py). SIL_PKG: another copy of the package
# (tests/python/test_import_rule.py checks that a deliberate violation fails here)
SIL_PKG ?= sil
check-sil:
	@$(PY) scripts/check_sil_imports.py $(SIL_PKG)

# ---------------------------------------------------------------- cross
cross-test:
	@scripts/cross-setup.sh aarch64-linux-gnu- build/aarch64-linux-gnu
	@$(MAKE) --no-print-directory CROSS_COMPILE=aarch64-linux-gnu- tests
	@$(MAKE) --no-print-directory CROSS_COMPILE=aarch64-linux-gnu- unit-test RUNNER="qemu-aarch64"
	@scripts/cross-setup.sh powerpc-linux-gnu- build/powerpc-linux-gnu
	@$(MAKE) --no-print-directory CROSS_COMPILE=powerpc-linux-gnu- tests
	@$(MAKE) --no-print-directory CROSS_COMPILE=powerpc-linux-gnu- unit-test RUNNER="qemu-ppc -cpu 750"

ARM_FLAGS := -mcpu=cortex-r5 -mfpu=vfpv3-d16 -mfloat-abi=hard -ffreestanding
cross-arm:
	@command -v arm-none-eabi-gcc >/dev/null || { echo "cross-arm: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi"; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc-arm-none-eabi libnewlib-arm-none-eabi >/dev/null; }
	@$(MAKE) --no-print-directory CROSS_COMPILE=arm-none-eabi- O=build/arm-none-eabi \
	    LIB_SRCS="$(CORE_SRCS)" EXTRA_CFLAGS="$(ARM_FLAGS)" build/arm-none-eabi/libhda.a
	@arm-none-eabi-size -t build/arm-none-eabi/libhda.a | tail -1

# ---------------------------------------------------------------- benches
# The replay benches (bench/bench_replay.c) push RECORDED frames of the default scenarios through the
# library: the full 30 Hz lunar stream (seed 1, --stride 1, 546 frames) and the default gantry run
# (seed 1). Scenarios and recordings are made here when missing and cached in out/bench/ (a
# recording is made again when the library changes: its config bytes come from hda_config_default;
# delete out/bench/*.npz after a simulator change). BENCH_FRAMES=N replays only the first N frames.
BENCH_DIR := out/bench
BENCH_LUNAR := $(BENCH_DIR)/lunar-seed1-s1
BENCH_GANTRY := $(BENCH_DIR)/gantry-seed1
BENCH_REPLAY := $(B)/bench/bench_replay
BENCH_OTHER := $(filter-out $(BENCH_REPLAY),$(BENCH_BINS))
BENCH_FRAMES ?=
BENCH_RECS := $(BENCH_LUNAR).hdarec $(BENCH_GANTRY).hdarec

$(BENCH_LUNAR).npz:
	@mkdir -p $(dir $@)
	$(PY) -m sil scenario --kind lunar --seed 1 --stride 1 --quiet --out $@
$(BENCH_GANTRY).npz:
	@mkdir -p $(dir $@)
	$(PY) -m sil scenario --kind gantry --seed 1 --quiet --out $@
$(BENCH_DIR)/%.hdarec: $(BENCH_DIR)/%.npz $(LIBSO) sil/record.py sil/run.py sil/flight/config.py sil/flight/quantise.py
	HDA_LIB=$(abspath $(LIBSO)) $(PY) -m sil record --scenario $< --out $@

# rebuilt once valgrind's header is installed (bench_replay --instr needs its client requests);
# bound at load time (-z now): no lazy symbol binding inside the first calls, which would make the
# counts depend on the environment by a few dozen instructions
$(BENCH_REPLAY): $(wildcard /usr/include/valgrind/callgrind.h)
$(BENCH_REPLAY): BENCH_LDFLAGS := -Wl,-z,now

bench:
	@scripts/setup.sh
	@$(MAKE) --no-print-directory benches $(BENCH_RECS)
	@for b in $(BENCH_OTHER); do $$b || exit 1; done
	@$(BENCH_REPLAY) $(if $(BENCH_FRAMES),--frames $(BENCH_FRAMES)) --csv $(BENCH_LUNAR).ms.csv $(BENCH_LUNAR).hdarec
	@$(BENCH_REPLAY) $(if $(BENCH_FRAMES),--frames $(BENCH_FRAMES)) --suffix _gantry --csv $(BENCH_GANTRY).ms.csv \
	    $(BENCH_GANTRY).hdarec | grep '^bench push_frame_ms_max_gantry '
	@$(BENCH_REPLAY) $(if $(BENCH_FRAMES),--frames $(BENCH_FRAMES)) --parts 2 --suffix _threads2 \
	    $(BENCH_LUNAR).hdarec | grep '^bench push_frame_ms_'

bench-instr:
	@scripts/setup.sh --bench
	@$(MAKE) --no-print-directory benches $(BENCH_RECS)
	@scripts/bench-instr.sh --replay $(BENCH_REPLAY) --lunar $(BENCH_LUNAR).hdarec --gantry $(BENCH_GANTRY).hdarec \
	    --out $(BENCH_DIR) $(if $(BENCH_FRAMES),--frames $(BENCH_FRAMES)) $(filter %/bench_haa,$(BENCH_OTHER))

# ---------------------------------------------------------------- demo
demo: setup all
	@$(PY) -m sil demo --kind lunar --link serial --out out/demo-lunar

demo-gantry: setup all
	@$(PY) -m sil demo --kind gantry --link serial --out out/demo-gantry

# make demo, make demo-gantry, a 3-run campaign and six fault-injection runs against the outputs recorded before issue 17's
# restructure (tests/reference/sil17/): every figure equal, the maps bit for bit
compare-outputs: setup all
	@$(PYTEST_ENV) $(PY) tests/compare_outputs.py

# side-by-side comparison with GDAL gdal_grid, small_gicp and KISS-ICP (issue 9)
compare: setup all
	@command -v gdal_grid >/dev/null 2>&1 || { apt-get update -qq >/dev/null 2>&1 || true; \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gdal-bin >/dev/null; }
	@$(PY) -m pip install -q --disable-pip-version-check -r sil/requirements-compare.txt
	@$(PY) -m sil compare --kind lunar --seed 1 --out out/compare

clean:
	rm -rf build out

# ================================================================ robustness (issue 8)
# make fuzz [FUZZ_SECONDS=60]  libFuzzer (clang) on every tests/fuzz/fuzz_*.c target, each for
#                              FUZZ_SECONDS; fails on a crash, sanitizer report or timeout
# make fuzz-replay             the same entry points built with $(CC) (no libFuzzer) on every file
#                              of tests/fuzz/corpus/<t>/ and tests/fuzz/regress/<t>/ (part of make test)
# make fuzz-corpus             regenerate the seed corpora (tests/fuzz/gen_corpus.c)
# make test SAN=1              everything under ASan + UBSan in build/san (libasan preloaded for pytest)
# make report                  flight-readiness report: memory, stack, cppcheck, clang-tidy, coverage
#
# The fuzz builds use small capacities so that one execution takes well under a millisecond.
FUZZ_CAPS := -DHDA_FPA_MAX_COLS=32 -DHDA_FPA_MAX_ROWS=32 -DHDA_DEM_MAX_COLS=64 -DHDA_DEM_MAX_ROWS=64 \
             -DHDA_HAA_MAX_RADIUS_CELLS=16
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang
FUZZ_HARNESS := $(sort $(wildcard tests/fuzz/fuzz_*.c))
FUZZ_TARGETS := $(FUZZ_HARNESS:tests/fuzz/fuzz_%.c=%)
FUZZ_LIB_SRCS := $(LIB_SRCS) $(GROUND_SRCS) fsw/src/app/fsw.c
FUZZ_HDRS := tests/fuzz/fuzz.h tests/fuzz/fuzz_hda.h

# --- replay build (gcc, the project's flags, SANFLAGS when SAN=1)
FR := $(B)/fuzz-replay
FR_LIB := $(FR)/libhda_fuzzcaps.a
FR_BINS := $(FUZZ_TARGETS:%=$(FR)/replay_%)
FR_CFLAGS := $(TEST_WARN) $(BASEFLAGS) $(CFLAGS) $(SANFLAGS) $(FUZZ_CAPS) $(INC) -Itests/fuzz

$(FR)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) $(FUZZ_CAPS) $(DEPFLAGS) -c $< -o $@

$(FR_LIB): $(FUZZ_LIB_SRCS:%.c=$(FR)/obj/%.o)
	rm -f $@
	$(AR) rcs $@ $^

$(FR)/h/%.o: tests/fuzz/%.c $(FUZZ_HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(FR_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(FR)/replay_%: $(FR)/h/fuzz_%.o $(FR)/h/replay.o $(FR_LIB)
	$(CC) $(SANFLAGS) -o $@ $^ -lm

$(FR)/gen_corpus: $(FR)/h/gen_corpus.o $(FR_LIB)
	$(CC) $(SANFLAGS) -o $@ $^ -lm

fuzz-replay: $(FR_BINS)
	@fail=0; total=0; for t in $(FUZZ_TARGETS); do \
	    out=$$($(FR)/replay_$$t tests/fuzz/corpus/$$t tests/fuzz/regress/$$t 2>&1); rc=$$?; \
	    n=$$(printf '%s\n' "$$out" | sed -n 's/^\([0-9]*\) inputs replayed$$/\1/p'); total=$$((total + $${n:-0})); \
	    if [ $$rc -ne 0 ]; then fail=$$((fail + 1)); printf '%s\n' "$$out"; echo "FAIL: fuzz-replay $$t (exit $$rc)"; \
	    else echo "fuzz-replay $$t: $$n inputs"; fi; \
	done; echo "fuzz-replay: $$((total)) inputs, $(words $(FUZZ_TARGETS)) targets, $$fail targets failed"; [ $$fail -eq 0 ]

fuzz-corpus: $(FR)/gen_corpus
	$(FR)/gen_corpus tests/fuzz/corpus

# --- libFuzzer build (clang), always in build/fuzz
FZ := build/fuzz
FZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FZ_CFLAGS := $(filter-out -Werror,$(WARN)) $(BASEFLAGS) -g -O1 $(FZ_SAN) $(FUZZ_CAPS) $(INC)

$(FZ)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FZ_CFLAGS) -fsanitize=fuzzer-no-link $(FZ_COV) $(DEPFLAGS) -c $< -o $@

# No comparison tracing in the numeric core: its float loops would spend most of the time in it.
$(FZ)/obj/fsw/src/core/%.o $(FZ)/obj/fsw/src/sr/%.o $(FZ)/obj/fsw/src/haa/%.o $(FZ)/obj/fsw/src/hda.o: \
    FZ_COV := -fno-sanitize-coverage=trace-cmp

$(FZ)/libhda_fuzz.a: $(FUZZ_LIB_SRCS:%.c=$(FZ)/obj/%.o)
	rm -f $@
	$(AR) rcs $@ $^

$(FZ)/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_HDRS) $(FZ)/libhda_fuzz.a
	$(FUZZ_CC) -std=c99 -Wall -Wextra -g -O1 $(FZ_SAN) -fsanitize=fuzzer $(FUZZ_CAPS) $(INC) -Itests/fuzz \
	    $< -o $@ $(FZ)/libhda_fuzz.a -lm

fuzz-build:
	@scripts/fuzz.sh setup
	@$(MAKE) --no-print-directory $(FUZZ_TARGETS:%=$(FZ)/fuzz_%)

fuzz: fuzz-build
	@scripts/fuzz.sh run $(FUZZ_SECONDS) $(FUZZ_TARGETS)

-include $(shell find $(FZ) -name '*.d' 2>/dev/null)

# --- pytest environment: the library and the app of this build (sanitized ones with SAN=1)
PYTEST_ENV := HDA_LIB=$(abspath $(LIBSO)) HDA_FSW=$(abspath $(APP))
ifeq ($(SAN),1)
# MAKEFLAGS emptied: tests that run `make build/host/libhda.so` must not inherit SAN=1
# libstdc++ preloaded with libasan: ASan's __cxa_throw interceptor needs it at start-up
# (matplotlib's C++ extensions otherwise abort in an ASan CHECK)
# HDA_TIMEOUT_SCALE: the harness's failure-detection timeouts (sil/flight/link/client.py) stretched for the
# slower sanitized build, so that its outcome does not depend on the load of the machine
PYTEST_ENV += HDA_TIMEOUT_SCALE=4 MAKEFLAGS= MAKELEVEL= LD_PRELOAD="$(shell $(CC) -print-file-name=libasan.so) $(shell $(CC) -print-file-name=libstdc++.so)" ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
              UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
endif

# --- flight-readiness report
report: setup
	@scripts/report.sh

.PHONY: fuzz fuzz-build fuzz-replay fuzz-corpus report

# ================================================================ processor in the loop (issue 18)
# make pil        the bare-metal image build/pil/hda_fsw.elf: the flight application and the library, the
#                 same sources as hda_fsw, over fsw/src/port/baremetal/ (start-up, PL011, PMU) for
#                 qemu-system-aarch64 -M virt -cpu cortex-a53; picolibc for libm and memcpy (Debian
#                 picolibc-aarch64-linux-gnu), no stdio, no heap
# make demo-pil   the default lunar scenario through the image under qemu (-icount shift=0) over the serial
#                 link, scored like any run, with the per-call AArch64 instruction counts (sil/flight/pil.py)
PIL_CC := aarch64-linux-gnu-gcc
PIL_O ?= build/pil
PIL_BM := fsw/src/port/baremetal
PIL_IMAGE := $(PIL_O)/hda_fsw.elf
PIL_ARCH := -mcpu=cortex-a53 -fno-pie -fno-stack-protector --specs=picolibc.specs
PIL_CFLAGS := $(WARN) $(BASEFLAGS) -O2 -g $(PIL_ARCH) $(INC) $(PIL_EXTRA_CFLAGS)
PIL_SRCS := $(LIB_SRCS) fsw/src/app/fsw.c $(sort $(wildcard $(PIL_BM)/*.c))
PIL_OBJS := $(PIL_SRCS:%.c=$(PIL_O)/obj/%.o) $(PIL_O)/obj/$(PIL_BM)/start.o
# the application's library calls go through the port's counters (fsw/src/port/baremetal/calls.h)
PIL_WRAP := -Wl,--wrap=hda_push_frame,--wrap=hda_finish_dem,--wrap=hda_run_haa

$(PIL_O)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(PIL_CC) $(PIL_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(PIL_O)/obj/%.o: %.S
	@mkdir -p $(dir $@)
	$(PIL_CC) -mcpu=cortex-a53 $(DEPFLAGS) -c $< -o $@

$(PIL_IMAGE): $(PIL_OBJS) $(PIL_BM)/link.ld
	$(PIL_CC) $(PIL_ARCH) -nostartfiles -static -no-pie -T $(PIL_BM)/link.ld $(PIL_WRAP) -Wl,--gc-sections \
	    -Wl,-Map,$(PIL_O)/hda_fsw.map -o $@ $(PIL_OBJS) -lc -lgcc
	@aarch64-linux-gnu-size $@

pil:
	@scripts/setup.sh --pil
	@$(MAKE) --no-print-directory $(PIL_IMAGE)

demo-pil: setup all pil
	@$(PY) -m sil demo --kind lunar --link pil --out out/demo-pil $(DEMO_PIL_ARGS)

-include $(shell find $(PIL_O) -name '*.d' 2>/dev/null)
.PHONY: pil demo-pil

# make pil-libm: glibc (host) and picolibc (the bare-metal image's libm) on the same arguments, bit for bit
PIL_PROBE := $(PIL_O)/libm_probe.elf
$(PIL_O)/obj/tests/pil/libm_probe.o: tests/pil/libm_probe.c
	@mkdir -p $(dir $@)
	$(PIL_CC) $(PIL_CFLAGS) -DHDA_BAREMETAL -c $< -o $@
$(PIL_PROBE): $(PIL_O)/obj/tests/pil/libm_probe.o $(PIL_O)/obj/$(PIL_BM)/start.o $(PIL_O)/obj/$(PIL_BM)/pl011.o
	$(PIL_CC) $(PIL_ARCH) -nostartfiles -static -no-pie -T $(PIL_BM)/link.ld -Wl,--gc-sections -o $@ $^ -lc -lgcc
$(B)/libm_probe: tests/pil/libm_probe.c
	@mkdir -p $(dir $@)
	$(CC) $(WARN) $(BASEFLAGS) -O2 $< -o $@ -lm
pil-libm: $(PIL_PROBE) $(B)/libm_probe
	@$(B)/libm_probe > $(PIL_O)/libm_host.txt
	@timeout 120 qemu-system-aarch64 -M virt -cpu cortex-a53 -m 256M -nodefaults -display none -monitor none \
	    -no-reboot -serial stdio -kernel $(PIL_PROBE) < /dev/null > $(PIL_O)/libm_pil.txt
	@$(PY) -m sil.flight.pil libm $(PIL_O)/libm_host.txt $(PIL_O)/libm_pil.txt
.PHONY: pil-libm
