# Sieve: one-command set-up, build, run and test on Debian 12 (see README.md).
# `make run`  installs missing Debian packages, builds (Release) and runs the pipeline on sample_scans/.
# `make test` does the same set-up, then runs every test in a Release tree and in an ASan+UBSan tree.

PACKAGES := cmake g++ make pkg-config ccache libpcl-dev libeigen3-dev liboctomap-dev libceres-dev \
            libflann-dev libcli11-dev libpcap-dev libgtest-dev libgmock-dev libbenchmark-dev \
            libtomlplusplus-dev zlib1g-dev libnanoflann-dev chromium \
            octomap-tools gdal-bin python3
JOBS     ?= $(shell nproc)
BUILD    ?= build
ASAN     ?= build-asan
OUT      ?= out
SUDO     := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
CMAKE_COMMON := -DSIEVE_WERROR=ON

.PHONY: all deps configure build run test test-release test-asan bench install clean format fuzz

all: build

# dpkg -s first, so a machine that has every package does no network work.
deps:
	@missing=""; for p in $(PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	fi

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_COMMON)

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j $(JOBS)

run: build
	@./scripts/run_samples.sh $(BUILD)/apps/sieve/sieve sample_scans $(OUT)

test-release: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

$(ASAN)/CMakeCache.txt: | deps
	cmake -S . -B $(ASAN) -DCMAKE_BUILD_TYPE=Debug -DSIEVE_SANITIZE=ON -DSIEVE_BENCH=OFF $(CMAKE_COMMON)

test-asan: deps $(ASAN)/CMakeCache.txt
	cmake --build $(ASAN) -j $(JOBS)
	cd $(ASAN) && ASAN_OPTIONS=alloc_dealloc_mismatch=0:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -LE no-sanitizer

test: test-release test-asan

bench: build
	./bench/run_benchmarks.sh $(BUILD)

# `make fuzz [FUZZ_SECONDS=600] [FUZZ_TARGETS="ply pcd"]`: the libFuzzer targets of tests/fuzz built with
# clang (ASan + UBSan), each run FUZZ_SECONDS, two at a time; the inputs they find stay in fuzz/corpus/ and
# crashes in fuzz/findings/ (docs/hardening.md). Not part of `make test`.
FUZZ         ?= build-fuzz
FUZZ_SECONDS ?= 300
FUZZ_TARGETS ?= bin label pcd ply las ptx xyz pcap pcapng poses toml_preset toml_config map_folder checkpoint
fuzz: deps build
	@command -v clang++-14 >/dev/null || $(SUDO) apt-get install -y -q --no-install-recommends clang-14
	cmake -S . -B $(FUZZ) -DCMAKE_CXX_COMPILER=clang++-14 \
	  -DCMAKE_BUILD_TYPE=Debug -DSIEVE_FUZZ=ON -DSIEVE_TESTS=OFF -DSIEVE_BENCH=OFF >/dev/null
	cmake --build $(FUZZ) -j $(JOBS) --target $(addprefix fuzz_,$(FUZZ_TARGETS))
	./scripts/fuzz.sh $(BUILD)/apps/sieve/sieve $(FUZZ)/tests/fuzz $(FUZZ_SECONDS) $(FUZZ_TARGETS)

install: build
	cmake --install $(BUILD)

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD) $(ASAN) $(OUT)
