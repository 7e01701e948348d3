# Two commands do all the set-up on a fresh machine (Python >= 3.10 with pip):
#   make run    install, then run the main job on the tiny grid (local Ray, CPU)
#   make test   install with the test extras, then run the test suite
PY ?= python3
OUT ?= out

.PHONY: torch install install-test run test bench

# torch: the CPU wheel this machine keeps on disk (fast); a GPU cluster brings its own CUDA build,
# which the open range in pyproject.toml accepts.
torch:
	@$(PY) -c "import torch" 2>/dev/null || $(PY) -m pip install -q torch==2.13.0

install: torch
	$(PY) -m pip install -q -e .

install-test: torch
	$(PY) -m pip install -q -e ".[test]"

run: install
	$(PY) -m datagen main --out $(OUT)/tiny

test: install-test
	$(PY) -m pytest -q

bench: install-test
	$(PY) bench/replicas.py
	$(PY) bench/generate.py
