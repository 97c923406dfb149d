# The two entry points of the README, and a few conveniences. Everything installs what it
# needs first (scripts/install-deps.sh is a no-op when all is there).
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: deps configure build demo test format-check sanitize tsan fuzz bench bench-deps clean

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	@bash tools/demo.sh $(BUILD)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# Every C++ file as .clang-format says (Debian's clang-format 14); CI runs this.
format-check:
	@command -v clang-format >/dev/null || { echo "format-check: clang-format is not installed (apt-get install clang-format)"; exit 1; }
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format --dry-run -Werror && echo "format-check: every C++ file is formatted"

# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (gcc), and the
# multithreaded tests under ThreadSanitizer. -O1 keeps the build short and the stacks honest;
# tools/sanitizers/ holds the suppressions, each with its reason. No Python module there: an
# instrumented extension cannot load into Debian's uninstrumented interpreter.
SAN_BUILD ?= build-asan
TSAN_BUILD ?= build-tsan
SAN_FLAGS = -O1 -g1 -fno-omit-frame-pointer
TSAN_TESTS ?= MapBuilder|Pipeline\.|Parallel|Reliability|Gicp|LoopClosure
# Long accuracy runs (minutes each under a sanitizer) whose code the shorter tests cover.
SAN_EXCLUDE ?= OfficeAt800Metres|AggressiveFiveHertz|PipelineShared|ResumedFromItsCheckpoint|TheOfficeIsFound
export ASAN_OPTIONS ?= detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS ?= print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS ?= suppressions=$(CURDIR)/tools/sanitizers/lsan.supp:print_suppressions=0
export TSAN_OPTIONS ?= suppressions=$(CURDIR)/tools/sanitizers/tsan.supp:halt_on_error=1:second_deadlock_stack=1
sanitize: deps
	@cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=None -DA1SLAM_BUILD_BENCH=OFF -DA1SLAM_WITH_PYTHON=OFF \
	  -DCMAKE_CXX_FLAGS="$(SAN_FLAGS) -fsanitize=address,undefined -fno-sanitize-recover=undefined" \
	  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
	  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
	@cmake --build $(SAN_BUILD) -j $(JOBS)
	@cd $(SAN_BUILD) && ctest --output-on-failure -j $(JOBS) -E '$(SAN_EXCLUDE)'

tsan: deps
	@cmake -S . -B $(TSAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=None -DA1SLAM_BUILD_BENCH=OFF -DA1SLAM_WITH_PYTHON=OFF \
	  -DA1SLAM_WITH_ROS=OFF -DA1SLAM_PARALLEL_STD_THREADS=ON -DCMAKE_CXX_FLAGS="$(SAN_FLAGS) -fsanitize=thread" \
	  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=thread" >/dev/null
	@cmake --build $(TSAN_BUILD) -j $(JOBS)
	@cd $(TSAN_BUILD) && ctest --output-on-failure -j $(JOBS) -R '$(TSAN_TESTS)' -E '$(SAN_EXCLUDE)'

# The parsers under libFuzzer (clang, ASan, UBSan), FUZZ_SECONDS each from the seed corpora
# in tests/fuzz/corpus (copied: the tree's seeds stay as they are). Findings land in
# $(FUZZ_BUILD)/findings/; a finding fails the target.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 30
FUZZ_PARSERS = $(shell sed -n 's/^set(A1SLAM_FUZZ_PARSERS \(.*\))/\1/p' tests/fuzz/parsers.cmake)
fuzz:
	@bash scripts/install-deps.sh --fuzz
	@CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DA1SLAM_WITH_ROS=OFF -DA1SLAM_WITH_PYTHON=OFF -DA1SLAM_BUILD_TESTS=OFF -DA1SLAM_BUILD_BENCH=OFF -DA1SLAM_FUZZ=ON \
	  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined" \
	  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS) --target $(addprefix fuzz_,$(FUZZ_PARSERS))
	@mkdir -p $(FUZZ_BUILD)/findings
	@for p in $(FUZZ_PARSERS); do \
	  rm -rf $(FUZZ_BUILD)/corpus/$$p && mkdir -p $(FUZZ_BUILD)/corpus/$$p && \
	  cp tests/fuzz/corpus/$$p/* $(FUZZ_BUILD)/corpus/$$p/ && \
	  echo "fuzz: $$p for $(FUZZ_SECONDS) s" && \
	  $(FUZZ_BUILD)/tests/fuzz/fuzz_$$p -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=2048 \
	    -max_len=65536 -artifact_prefix=$(FUZZ_BUILD)/findings/$$p- -print_final_stats=1 \
	    $(FUZZ_BUILD)/corpus/$$p 2>$(FUZZ_BUILD)/fuzz_$$p.log || \
	  { tail -40 $(FUZZ_BUILD)/fuzz_$$p.log; echo "fuzz: $$p: finding in $(FUZZ_BUILD)/findings"; exit 1; }; \
	  grep -h "stat::number_of_executed_units" $(FUZZ_BUILD)/fuzz_$$p.log; \
	done

bench: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DA1SLAM_BENCH_PCL=$$(dpkg -s libpcl-dev >/dev/null 2>&1 && echo ON || echo OFF) $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)
	@bash tools/bench.sh $(BUILD)

bench-deps:
	@bash scripts/install-deps.sh --bench

clean:
	@rm -rf $(BUILD)
