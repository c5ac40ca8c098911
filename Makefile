# frictionfmu: the two commands of the README are `make demo` and `make test`; both set up everything.
PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
GEN    := $(shell command -v ninja >/dev/null 2>&1 && echo "-G Ninja")
JOBS   ?= 2

.PHONY: all venv fmus test test-fast demo bench sanitize fuzz lint clean

all: fmus

$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --disable-pip-version-check -r requirements.lock
	$(VPY) -m pip install -q --disable-pip-version-check --no-deps -e .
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

clean:
	rm -rf build results
