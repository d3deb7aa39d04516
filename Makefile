VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv demo test lint bench clean

$(STAMP): pyproject.toml requirements-causal-world.txt
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[all,dev]'
	$(PY) -m pip install -q --no-deps -r requirements-causal-world.txt
	touch $(STAMP)

venv: $(STAMP)

## Record a small counterfactual dataset into recordings/, print its summary, fit the CF model,
## write its predictions as a Rerun recording (open it with: rerun runs/cf/demo/viz.rrd).
demo: $(STAMP)
	$(VENV)/bin/cfdata record --count 200 --workers 2 --seed 0 --out recordings/demo.mcap --force
	$(VENV)/bin/cfdata info recordings/demo*.mcap
	$(VENV)/bin/cfmodels fit recordings/demo*.mcap --epochs 10 --seed 0 --out runs/cf/demo --force
	$(VENV)/bin/cfmodels viz recordings/demo-01of02.mcap --model runs/cf/demo --out runs/cf/demo/viz.rrd --force

test: $(STAMP)
	$(PY) -m pytest

lint: $(STAMP)
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check .

bench: $(STAMP)
	$(PY) benchmarks/bench_record.py
	$(PY) benchmarks/bench_read.py
	$(PY) benchmarks/bench_fit.py
	$(PY) benchmarks/bench_sac.py
	$(PY) benchmarks/bench_viz.py
	$(PY) benchmarks/bench_startup.py

clean:
	rm -rf $(VENV) .pytest_cache
