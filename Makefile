# The two commands of README.md: `make test` and `make demo`. Both run scripts/setup first.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
# ccache keys on paths relative to the checkout, so clones and worktrees share one cache (with -g,
# ccache also hashes the working directory unless told not to; debug info then names the first
# checkout that compiled a file).
export CCACHE_BASEDIR ?= $(CURDIR)
export CCACHE_NOHASHDIR ?= 1
ifeq ($(CI),true)
  CMAKE_FLAGS += -DTK_WERROR=ON
endif

.PHONY: all setup configure build test demo bench fuzz clean sanitize faces tunnels roadways

all: build

setup:
	@scripts/setup

configure: setup
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

# The tests, then a smoke run of every fuzz target: a fixed number of inputs from a fixed seed
# on its seeds (scripts/fuzz, build-fuzz), so that it explores the same inputs on every machine.
FUZZ_SMOKE_RUNS ?= 2000
test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900
	@FUZZ_RUNS=$(FUZZ_SMOKE_RUNS) scripts/fuzz

demo: build
	@scripts/demo $(BUILD)

# Unit tests under AddressSanitizer + UBSan (a separate build folder, part of CI: .ci/run).
# -O1 -g with assertions on: unoptimised, the heavy tests take 10-15 min each. Only the unit-test
# executables are built (target tk_unit_tests); tests labelled `heavy` are left out (see
# tk_heavy_tests in cmake/TkTargets.cmake). Any sanitizer report aborts the test, so it fails.
# Without -Werror even in CI: the main build enforces the warnings; this build checks behaviour,
# and its objects stay the same with and without CI=true (one compiler cache for both).
SANITIZE_FLAGS = -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_FLAGS_DEBUG="-O1 -g" -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
  -DTK_SANITIZE=address,undefined
export ASAN_OPTIONS ?= abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=0
export UBSAN_OPTIONS ?= print_stacktrace=1:halt_on_error=1
sanitize: setup
	@cmake -S . -B $(BUILD)-asan -G Ninja $(SANITIZE_FLAGS) $(filter-out -DTK_WERROR=ON,$(CMAKE_FLAGS)) >/dev/null
	@cmake --build $(BUILD)-asan -j $(JOBS) --target tk_unit_tests
	@cd $(BUILD)-asan && ctest --output-on-failure -j $(JOBS) -L unit -LE heavy --timeout 900

bench: build
	@scripts/bench

# The workflows (docs/campaigns.md): make faces FACES="a b" -j2, make tunnels, make roadways.
faces: build
	@$(MAKE) --no-print-directory -f workflows/face.mk BIN=$(BUILD)/bin $(if $(FACES),FACES="$(FACES)")
tunnels: build
	@$(MAKE) --no-print-directory -f workflows/tunnel.mk BIN=$(BUILD)/bin $(if $(TUNNELS),TUNNELS="$(TUNNELS)")
roadways: build
	@$(MAKE) --no-print-directory -f workflows/roadway.mk BIN=$(BUILD)/bin $(if $(ROADWAYS),ROADWAYS="$(ROADWAYS)")

# Every fuzz target for FUZZ_SECONDS (default 600 s each).
FUZZ_SECONDS ?= 600
fuzz: setup
	@scripts/fuzz $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD) $(BUILD)-asan $(BUILD)-fuzz
