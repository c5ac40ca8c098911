# frictionfmu: the two commands of the README are `make demo` and `make test`; both set up everything.
PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
GEN    := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")
JOBS   ?= 2

.PHONY: all venv fmus fmus-asan test test-fast demo bench sanitize fuzz lint clean

all: fmus

$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --disable-pip-version-check -r requirements.lock
	$(VPY) -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

venv: $(STAMP)

fmus: $(STAMP)
	cmake -S . -B build $(GEN) -DPython3_EXECUTABLE=$(abspath $(VPY)) -DCMAKE_BUILD_TYPE=Release >/dev/null
	cmake --build build -j $(JOBS)

lint: $(STAMP)
	$(VPY) -m ruff check tools tests benchmarks

test: fmus lint
	$(VPY) -m pytest -q -n $(JOBS) tests

demo: fmus
	$(VENV)/bin/frictionfmu demo --out results

bench: fmus
	$(VPY) benchmarks/run.py

# Reliability under hostile use (issue 8). `make sanitize`: every FMU built with ASan+UBSan (build-asan/), then
# the fuzzer (tests/fuzz_fmi.py, children with the ASan runtime preloaded), the C stress drivers (LeakSanitizer
# on) and the conformance tests run against it; any sanitizer report fails. `make fuzz`: long fuzz campaigns,
# FUZZ_SECONDS of wall time on the plain build, then as long on the sanitizer build (seed: FUZZ_SEED).
ASAN_RT      = $(shell gcc -print-file-name=libasan.so)
SAN_OPTS     = ASAN_OPTIONS=detect_leaks=0:halt_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
FUZZ_SECONDS ?= 300
FUZZ_SEED    ?= $(shell date +%Y%m%d)

fmus-asan: $(STAMP)
	cmake -S . -B build-asan $(GEN) -DPython3_EXECUTABLE=$(abspath $(VPY)) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DFRICTIONFMU_SANITIZE=ON -DFRICTIONFMU_DOC_PLOTS=OFF >/dev/null
	cmake --build build-asan -j $(JOBS)

sanitize: fmus-asan
	FRICTIONFMU_BUILD=build-asan FRICTIONFMU_SANITIZE=1 STRESS_DRIFT_STEPS=1000000 \
	  $(VPY) -m pytest -q -n $(JOBS) tests/test_fuzz_fmi.py tests/test_fmu_stress.py; rc=$$?; \
	LD_PRELOAD=$(ASAN_RT) $(SAN_OPTS) FRICTIONFMU_BUILD=build-asan $(VPY) -m pytest -q -n $(JOBS) -p no:cacheprovider \
	  tests/test_fmi_conformance.py -k "not archive_is_complete and not source_round_trip" || rc=1; \
	$(VPY) tests/fuzz_fmi.py --summary build-asan/fuzz-report; exit $$rc

fuzz: fmus fmus-asan
	FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_SEED=$(FUZZ_SEED) $(VPY) -m pytest -q -n $(JOBS) tests/test_fuzz_fmi.py; \
	rc=$$?; $(VPY) tests/fuzz_fmi.py --summary build/fuzz-report; \
	FRICTIONFMU_BUILD=build-asan FRICTIONFMU_SANITIZE=1 FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_SEED=$(FUZZ_SEED) \
	  $(VPY) -m pytest -q -n $(JOBS) tests/test_fuzz_fmi.py || rc=1; \
	$(VPY) tests/fuzz_fmi.py --summary build-asan/fuzz-report; exit $$rc

clean:
	rm -rf build build-asan results
