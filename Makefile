# The two entry points of the README, and a few conveniences. Everything installs what it
# needs first (scripts/install-deps.sh is a no-op when all is there).
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: deps configure build demo test format-check bench bench-deps clean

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

bench: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DA1SLAM_BENCH_PCL=$$(dpkg -s libpcl-dev >/dev/null 2>&1 && echo ON || echo OFF) $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)
	@bash tools/bench.sh $(BUILD)

bench-deps:
	@bash scripts/install-deps.sh --bench

clean:
	@rm -rf $(BUILD)
