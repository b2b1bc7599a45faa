# Two entry points (see README): `make demo` runs a small collision end to end,
# `make test` runs the test suite.  Both create the environment in .venv if missing.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.porosph-installed

.PHONY: demo test test-fast check book bench clean-cache browser

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r environment.txt
	$(PY) -m pip install -q --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/porosph run --rt 10 --rp 6 --phi 0.35 --v 25 --spacing-mm 12 --out runs/demo

# The test command of the README and of CI: the unit/physics suite, then the replication
# check: re-simulate the committed CI subsets of the paper's table rows at the ci tier (every
# data/baselines/*.json, one per physics version, about 10 minutes each on 2 cores) and
# fail if the outcome agreement with the tables falls below a committed baseline.
test: browser test-fast check

# Debian's chromium for the book's browser check (tests/test_book.py); installed with apt when
# missing and possible (root), else that one test is skipped with a message.
browser:
	@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null \
	  && (apt-get install -y -q chromium >/dev/null 2>&1 || (apt-get update -q >/dev/null 2>&1 \
	  && apt-get install -y -q chromium >/dev/null 2>&1)) ; } || echo "chromium not installed: browser check skipped"

test-fast: $(STAMP) clean-cache
	$(PY) -m pytest -q

check: $(STAMP)
	$(VENV)/bin/porosph check

book: $(STAMP)
	$(VENV)/bin/porosph book

bench: $(STAMP)
	$(PY) benchmarks/step_throughput.py

# numba's on-disk cache does not notice edits to functions inlined from other modules;
# tests always start from a fresh cache.
clean-cache:
	find porosph -name '*.nbi' -delete -o -name '*.nbc' -delete
