# Two commands do all the set-up: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test test-slow lint derive bench clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/catapult demo --out out/demo

# --dist loadscope: a module's tests on one worker, so its module fixtures (the wheel built and installed, the
# generated C compiled) are built once, not once per worker.
test: $(STAMP)
	$(VENV)/bin/ruff check .
	MPLBACKEND=Agg $(PY) -m pytest -m "not slow" -q -n auto --dist loadscope

test-slow: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -m slow -q

lint: $(STAMP)
	$(VENV)/bin/ruff check .

derive: $(STAMP)
	$(VENV)/bin/catapult derive

bench: $(STAMP)
	$(PY) benchmarks/run_all.py

clean:
	rm -rf $(VENV) out build *.egg-info
