# The two commands: `make run` and `make test`. Both install what is missing first.
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build run test test-sanitize fuzz bench results clean

all: build

deps:
	@bash scripts/deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The paper's outdoor cutting experiment (Section 4.4), its log and its figures in results/cut.
run: build
	./$(BUILD_DIR)/amfce run cut --force
	/usr/bin/python3 tools/plot_results.py results/cut

# The whole suite, then the same suite built with AddressSanitizer + UndefinedBehaviorSanitizer.
test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)
	@$(MAKE) --no-print-directory test-sanitize

SANITIZE_DIR ?= build-sanitize
test-sanitize: deps
	@cmake -S . -B $(SANITIZE_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAMFCE_SANITIZE=ON -DAMFCE_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(SANITIZE_DIR) -j $(JOBS)
	cd $(SANITIZE_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j $(JOBS)

# Fuzz the parameter and scenario loaders for FUZZ_SECONDS (libFuzzer, clang, ASan + UBSan).
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
fuzz:
	@bash scripts/deps.sh fuzz
	@CC=clang CXX=clang++ cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAMFCE_FUZZ=ON -DAMFCE_SANITIZE=ON \
	  -DAMFCE_BUILD_TESTS=OFF -DAMFCE_BUILD_BENCH=OFF -DAMFCE_BUILD_PYTHON=OFF >/dev/null
	@cmake --build $(FUZZ_DIR) -j $(JOBS) --target amfce_fuzz
	@mkdir -p $(FUZZ_DIR)/corpus $(FUZZ_DIR)/artifacts
	@cp -n fuzz/corpus/* scenarios/*.yaml $(FUZZ_DIR)/corpus/ 2>/dev/null || true
	$(FUZZ_DIR)/amfce_fuzz -max_total_time=$(FUZZ_SECONDS) -timeout=5 -rss_limit_mb=2048 \
	  -artifact_prefix=$(FUZZ_DIR)/artifacts/ $(FUZZ_DIR)/corpus

# Regenerates docs/results.md and docs/figures/ from scratch.
results: build
	/usr/bin/python3 tools/make_results.py --runs $(or $(RUNS),1000) --threads $(JOBS)

bench: build
	./$(BUILD_DIR)/amfce_bench

clean:
	rm -rf $(BUILD_DIR) $(SANITIZE_DIR) $(FUZZ_DIR)
