# The two commands of the README's quick start. Both create .venv on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install oracle demo test lint bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -m venv $(VENV) 2>/dev/null || { apt-get update -qq && apt-get install -y -qq python3-venv && $(PYTHON) -m venv $(VENV); }
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]"
	$(VENV)/bin/icubkin warmup --quiet  # compile and cache every kernel: first calls then take < 2 s
	@touch $(STAMP)

# The KDL oracle tests need Debian's python3-pykdl (outside the venv); install it when we can.
oracle:
	@/usr/bin/python3 -c "import PyKDL" 2>/dev/null || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
	  (apt-get update -qq && apt-get install -y -qq python3-pykdl python3-numpy >/dev/null) || \
	  echo "note: python3-pykdl is not installed; the KDL oracle tests will be skipped"; }

demo: install
	$(VENV)/bin/icubkin reproduce --out report

test: install oracle
	$(PY) -m pytest -q -n auto  # pytest-xdist: one worker per core

lint: install
	$(VENV)/bin/ruff check src tests
	$(VENV)/bin/ruff format --check src tests
	$(VENV)/bin/mypy

bench: install
	$(PY) -m pip install -q -e ".[bench]"
	$(PY) bench/bench_kinematics.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
