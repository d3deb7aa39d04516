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

## Record 1,500 counterfactual triplets (canonical starts, mass and friction over wide ranges) into
## recordings/, print their summary, fit the CF model (15 epochs) into runs/cf/demo, record 20 new
## triplets with another seed and write the model's predictions on them as a Rerun recording.
## About 3 minutes on 2 cores.
DEMO_RANGES := block_mass=0.015:0.2,floor_friction=0.3:1.2
demo: $(STAMP)
	$(VENV)/bin/cfdata record --count 1500 --workers 2 --seed 0 --factual canonical \
	  --confounder-range $(DEMO_RANGES) --out recordings/demo.mcap --force
	$(VENV)/bin/cfdata info recordings/demo.manifest.json
	$(VENV)/bin/cfmodels fit recordings/demo.manifest.json --epochs 15 --seed 0 --out runs/cf/demo --force
	$(VENV)/bin/cfdata record --count 20 --seed 1 --factual canonical \
	  --confounder-range $(DEMO_RANGES) --out recordings/demo-new.mcap --force
	$(VENV)/bin/cfmodels viz recordings/demo-new.mcap --model runs/cf/demo --out runs/cf/demo/viz.rrd --force
	@$(PY) scripts/demo_summary.py runs/cf/demo runs/cf/demo/viz.rrd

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
	$(PY) benchmarks/bench_ray.py

clean:
	rm -rf $(VENV) .pytest_cache
