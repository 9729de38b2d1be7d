# gearqual -- build, test, report, bench.
#
#   make            build ./gearqual (checks the Debian packages first)
#   make test       build and run every test (the Slurm study test, then Check); prints the runner's summary
#   make slurm-test the study executors on a localhost Slurm cluster alone
#   make report     run the default case (reference/xiao2018) into out/
#   make bench      speed and memory figures of each stage
#   make asan       the test suite under AddressSanitizer + UBSan
#   make valgrind   a whole run under valgrind (VALGRIND_CASE, default Lin & Parker N=3)
#   make fuzz       fuzz the case reader for FUZZ_SECONDS (libFuzzer, clang)
#   make deps       install missing packages (root) or print the apt-get line

CC      ?= cc
PKGS    := lapacke openblas fftw3 cairo fontconfig osmesa libpng inih jansson nlopt nettle
BUILD   ?= build
OPT     ?= -O2
SAN     ?=
DEPS_OK := $(BUILD)/.deps-ok

PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
# OSMesa is not linked: src/render/modeshape3d.c opens it at its first use (dlopen)
PKG_LIBS   = $(shell pkg-config --libs $(filter-out osmesa,$(PKGS)) 2>/dev/null)
GIT_COMMIT := $(shell git rev-parse HEAD 2>/dev/null || echo unknown)$(shell git diff --quiet HEAD -- 2>/dev/null || echo -dirty)

CFLAGS  += -std=c11 $(OPT) -g -Wall -Wextra -Werror -fopenmp $(SAN) \
           -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -include $(BUILD)/gq_commit.h \
           -Iinclude -Iinclude/gearqual $(PKG_CFLAGS)
LDLIBS  += $(PKG_LIBS) -lsundials_arkode -lsundials_nvecserial -lhpdf -lm -fopenmp $(SAN)

LIB_SRC  := $(shell find src -name '*.c' ! -path 'src/cli/main.c' | sort)
LIB_OBJ  := $(LIB_SRC:%.c=$(BUILD)/%.o)
TEST_SRC := $(sort $(wildcard tests/unit/test_*.c))
TEST_OBJ := $(TEST_SRC:%.c=$(BUILD)/%.o) $(BUILD)/tests/unit/fixtures.o $(BUILD)/tests/run_tests.o
HDRS     := $(wildcard include/gearqual/*.h) $(shell find src -name '*.h')

.PHONY: all test slurm-test report bench asan valgrind fuzz deps clean check-deps calibrate-check uq-campaign FORCE
all: gearqual

$(DEPS_OK): scripts/deps.sh
	@sh scripts/deps.sh
	@mkdir -p $(BUILD) && touch $@

deps:
	@sh scripts/deps.sh

# The build's commit (provenance in every report), rewritten only when it changes.
$(BUILD)/gq_commit.h: FORCE
	@mkdir -p $(BUILD)
	@echo '#define GQ_GIT_COMMIT "$(GIT_COMMIT)"' > $@.tmp
	@cmp -s $@.tmp $@ 2>/dev/null && rm -f $@.tmp || mv $@.tmp $@
FORCE:

$(BUILD)/%.o: %.c $(HDRS) | $(DEPS_OK) $(BUILD)/gq_commit.h
	@mkdir -p $(dir $@)
	@echo "  CC $<"
	@$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/libgearqual.a: $(LIB_OBJ)
	@rm -f $@
	@ar rcs $@ $^

$(BUILD)/gearqual: $(BUILD)/src/cli/main.o $(BUILD)/libgearqual.a
	@echo "  LD $@"
	@$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS)

gearqual: $(BUILD)/gearqual
	@cp $< $@.tmp && mv -f $@.tmp $@   # a new inode: a running ./gearqual keeps its pages

# Each tests/unit/test_NAME.c defines `Suite *suite_NAME(void)`; the list is generated.
$(BUILD)/src/cli/main.o $(BUILD)/src/cli/pipeline.o $(BUILD)/src/io/results_json.o: $(BUILD)/gq_commit.h

$(BUILD)/tests/suites.h: $(TEST_SRC) | $(DEPS_OK)
	@mkdir -p $(dir $@)
	@for f in $(TEST_SRC); do n=$$(basename $$f .c); echo "GQ_SUITE(suite_$${n#test_})"; done > $@

$(BUILD)/tests/run_tests.o: tests/run_tests.c $(BUILD)/tests/suites.h $(HDRS) | $(BUILD)/gq_commit.h
	@mkdir -p $(dir $@)
	@$(CC) $(CFLAGS) -I$(BUILD)/tests $(shell pkg-config --cflags check) -c $< -o $@

$(BUILD)/tests/%.o: tests/%.c $(HDRS) tests/unit/fixtures.h | $(DEPS_OK) $(BUILD)/gq_commit.h
	@mkdir -p $(dir $@)
	@echo "  CC $<"
	@$(CC) $(CFLAGS) $(shell pkg-config --cflags check) -c $< -o $@

$(BUILD)/run_tests: $(TEST_OBJ) $(BUILD)/libgearqual.a
	@echo "  LD $@"
	@$(CC) $(CFLAGS) -o $@ $^ $(shell pkg-config --libs check) $(LDLIBS)

# The suite runs twice: optimised, then under ASan + UBSan (CI runs exactly this).
# First the study executors on a localhost Slurm cluster (tests/slurm/run.sh): PASS, or
# SKIP with the reason when the daemons cannot start here; only a real mismatch fails.
test: $(BUILD)/run_tests gearqual
	@sh tests/slurm/run.sh
	@$(BUILD)/run_tests
	@$(MAKE) --no-print-directory asan

# A failed check is a verdict in the package, not a build failure: only bad
# input (exit 2) or a crash stops make.
report: gearqual
	@./gearqual run reference/xiao2018 -o out; rc=$$?; \
	if [ $$rc -ge 2 ]; then exit $$rc; fi; \
	echo "gearqual: evidence package written to out/ (exit $$rc: 0 = every check passes, 1 = a check failed; see out/report.pdf)"

slurm-test: gearqual
	@sh tests/slurm/run.sh

bench: $(BUILD)/gearqual
	@$(BUILD)/gearqual bench

# Reproducibility of the flagship's calibration: `gearqual calibrate` from the
# priors must write the committed model.ini (4 significant digits) at a cost no
# higher than the committed one. Minutes of CPU, so not part of `make test`.
CALIB_CASE ?= reference/xiao2018
UQ_CASE ?= reference/xiao2018
calibrate-check: $(BUILD)/gearqual
	@GEARQUAL=$(BUILD)/gearqual scripts/calibrate_check.sh $(CALIB_CASE)

# the posterior sampling campaign of the flagship (u_input of every prediction): plan, run on
# every core, merge, copy reference/xiao2018/u_input.ini (minutes of CPU; not part of make test)
uq-campaign: $(BUILD)/gearqual
	@GEARQUAL=$(BUILD)/gearqual scripts/uq_campaign.sh $(UQ_CASE)

asan:
	@$(MAKE) --no-print-directory BUILD=build-asan OPT=-O1 SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" build-asan/run_tests
	@echo "  ASan + UBSan: build-asan/run_tests"
	@ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp CK_FORK=no build-asan/run_tests

# valgrind on a whole run (default the Lin & Parker case; VALGRIND_CASE=reference/xiao2018 for the
# flagship, about 25 min under valgrind). Fails on any error or leak not in tests/valgrind.supp.
VALGRIND_CASE ?= reference/lin_parker1999/n3
valgrind: gearqual
	valgrind --leak-check=full --show-leak-kinds=definite,possible --errors-for-leak-kinds=definite,possible \
	    --suppressions=tests/valgrind.supp --error-exitcode=9 ./gearqual run $(VALGRIND_CASE) -o build/valgrind-out -q; \
	rc=$$?; if [ $$rc -ge 2 ]; then exit $$rc; fi

FUZZ_SECONDS ?= 300
fuzz:
	@sh tests/fuzz/run.sh $(FUZZ_SECONDS)

clean:
	rm -rf build build-asan gearqual
