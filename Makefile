# Quick start: `make videos` (every scenario -> videos/*.mp4 + .png) and `make test`.
PYTHON ?= python3.11
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: videos test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,progress,cluster]'
	touch $(STAMP)

videos: $(STAMP)
	$(BIN)/rectform run scenarios --video-dir videos --out out

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/rectform bench
	$(BIN)/python benchmarks/bench_controller.py
	$(BIN)/python benchmarks/bench_render.py

clean:
	rm -rf $(VENV) out
