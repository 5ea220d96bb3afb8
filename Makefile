# aquatof: set-up, build, test, demo. Every target installs what it needs first (Debian 12
# packages via apt-get; sudo is used when not root), so a fresh machine needs only `make`.
BUILD ?= build
JOBS ?= 2
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

DEB_PACKAGES := build-essential cmake ninja-build pkg-config git clang-format \
  libembree-dev libeigen3-dev libopencv-dev libopenexr-dev libcgal-dev libceres-dev \
  libgtest-dev libgmock-dev libbenchmark-dev libtinygltf-dev libtbb-dev libyaml-cpp-dev \
  libcli11-dev nlohmann-json3-dev python3-numpy python3-matplotlib python3-pil \
  python3-openimageio \
  cloudcompare slurm-wlm munge
# The benchmarks' peer (Open3D 0.16), installed by `make bench` only.
BENCH_PACKAGES := python3-open3d

.PHONY: all deps bench-deps configure build test demo bench format clean

all: build

deps:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "make deps: installing$$missing"; \
	  if [ "$$(id -u)" -eq 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi

bench-deps:
	@$(MAKE) --no-print-directory deps DEB_PACKAGES="$(DEB_PACKAGES) $(BENCH_PACKAGES)"

configure: deps
	@if [ ! -f $(BUILD)/build.ninja ]; then cmake -S . -B $(BUILD) -G Ninja $(CMAKE_FLAGS); fi

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

demo: build
	$(BUILD)/aquatof demo --out out/demo --force

bench: bench-deps build
	$(BUILD)/bench/sim_bench
	$(BUILD)/bench/recon_bench
	$(BUILD)/bench/tsdf_bench
	$(BUILD)/bench/fusion_bench

format:
	git ls-files '*.cpp' '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD)
