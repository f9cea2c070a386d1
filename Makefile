# Quick start: `make videos` (every scenario -> videos/*.mp4 + .png) and `make test`.
# Both install the locked versions (requirements.lock) into .venv, so a fresh machine runs
# what was tested; `make lock` refreshes the lock, `make test-latest` tries the newest
# versions pyproject.toml allows (docs/reproducibility.md).
PYTHON ?= python3.11
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
UV     := uv==0.13.15
EXTRAS := test,progress,cluster,qp,env,orca,ci

.PHONY: videos test check-media lint bench clean lock test-latest figures comparison docs robustness-doc \
	diagnostics certificates robots-doc benchmark

$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	@# an editable install writes no bytecode, and where PYTHONDONTWRITEBYTECODE is set no
	@# process does: every command would compile rectform's modules from source
	$(BIN)/python -m compileall -q sim controllers
	touch $(STAMP)

# Every scenario runs; only those whose record (videos/<name>.json) no longer matches are
# drawn again; then the figures of README.md and docs/ are written from the records.
videos: $(STAMP)
	$(BIN)/rectform run scenarios --video-dir videos --out out --only-changed --sensitivity 4
	$(BIN)/rectform run scenarios/robustness --video-dir videos --out out --only-changed --sensitivity 4
	$(BIN)/python -m tools.figures

figures: $(STAMP)
	$(BIN)/python -m tools.figures

# The repository's own generators (tools/, not installed): the generated blocks of docs/
# (the field reference, the table of margins; robustness-doc runs for a few minutes), the
# diagnostics' measured rates (docs/records/diagnostics.json) and the certificate record
# (scenarios/certificates.json).
docs: $(STAMP)
	$(BIN)/python -m tools.schema_doc
	$(BIN)/python -m tools.margin_table

robustness-doc: $(STAMP)
	$(BIN)/python -m tools.robustness_doc

diagnostics: $(STAMP)
	$(BIN)/python -m tools.diagnostics --write --rows docs/records/diagnostics.json
	$(BIN)/python -m tools.speed_measure --write --rows docs/records/speed.json

certificates: $(STAMP)
	$(BIN)/python -m tools.certificate_record

# docs/robots.md's table: the shipped differential-drive scenarios swept over 200 drawn starts
# as unicycles and as double integrators (rows in docs/records/robots.json; its time in
# docs/performance.md, "From a fresh clone").
robots-doc: $(STAMP)
	$(BIN)/python -m tools.robots_sweeps files out/robots
	for f in out/robots/*.yaml; do \
	  $(BIN)/rectform sweep $$f --runs 200 --workers 2 --no-progress \
	    --out out/robots/$$(basename $$f .yaml) || [ $$? -eq 1 ] || exit 2; done
	$(BIN)/python -m tools.robots_sweeps store out/robots

# docs/comparison.md: every shipped scenario under every contender (records in
# docs/records/compare/; not those too long for CI's full run), the side-by-side video
# of theorem1_swap (paper, cbf, nominal), docs/examples/ under every contender (records in
# docs/records/examples/) and the sweep of docs/examples/sweeps/ (records in
# docs/records/sweeps/).
CONTENDERS = paper,cbf,cbf:centralized,cbf:braking,cbf:braking:centralized,orca,nominal
# The sweep runs in groups CONTENDERS@RUNS, each job short (a group with fewer runs would
# have the sweep's first seeds).
SWEEP_GROUPS = paper,nominal,orca@200 cbf:centralized@200 cbf@200 cbf:braking:centralized@200 \
	cbf:braking@200
comparison: $(STAMP)
	rm -rf out/compare
	for f in scenarios/*.yaml; do \
	  grep -q '^# rectform: no-full-run-in-ci' $$f && continue; \
	  $(BIN)/rectform compare $$f --controllers $(CONTENDERS) --no-video --no-progress \
	    --out out/compare/$$(basename $$f .yaml) || [ $$? -eq 1 ] || exit 2; done
	$(BIN)/rectform compare scenarios/theorem1_swap.yaml --no-progress --out out/compare-video \
	  --video videos/compare_theorem1_swap.mp4 --camera follow --size 576x320
	rm -rf out/compare-examples
	for f in docs/examples/*.yaml; do \
	  $(BIN)/rectform compare $$f --controllers $(CONTENDERS) --no-video \
	    --no-progress --out out/compare-examples/$$(basename $$f .yaml) \
	    || [ $$? -eq 1 ] || exit 2; done
	rm -rf out/compare-sweeps
	for f in docs/examples/sweeps/*.yaml; do k=0; for g in $(SWEEP_GROUPS); do k=$$((k + 1)); \
	  $(BIN)/rectform compare $$f --controllers $${g%@*} --runs $${g#*@} --no-video \
	    --no-progress --out out/compare-sweeps/$$(basename $$f .yaml)-$$k \
	    || [ $$? -eq 1 ] || exit 2; done; done
	$(BIN)/python -m tools.figures --store-comparisons out/compare \
	  --store-examples out/compare-examples --store-sweeps out/compare-sweeps

# docs/benchmark.md's tables and README's headline: formation-v1's dev seeds 0 and 1 under the
# built-in contenders, run afresh into docs/records/benchmark/ (leaderboard.json, its rows,
# leaderboard.md, benchmark.png), then the tables written from that leaderboard.
benchmark: $(STAMP)
	rm -rf docs/records/benchmark
	$(BIN)/rectform benchmark --seeds 0,1 --no-progress --out docs/records/benchmark
	$(BIN)/python -m tools.benchmark_doc

# The unit suite (tests/; `pytest -m "not slow"` is its quick part) on two processes
# (pytest-xdist: docs/performance.md has the time against one), then the committed media and
# records against the code.
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/python -m pytest -q -n 2 tests
	$(MAKE) check-media

# Every shipped scenario runs in full and is held to its record beside its video
# (videos/<name>.json): a code change that moves a trajectory fails here until `make videos`.
check-media: $(STAMP)
	$(BIN)/python -m pytest -q scenarios --rectform-records videos

# The lock: one version of every package for every Python the workflow tests (3.11 and
# 3.12), resolved for the oldest and then held across the others, with hashes. uv prefers
# the versions already in its output file, so seeding it with the current lock keeps every
# pin that still satisfies pyproject.toml (a new dependency does not bump the others).
lock:
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet $(UV)
	cp requirements.lock .venv-lock/pins.txt
	printf 'setuptools>=77\n' | .venv-lock/bin/uv pip compile pyproject.toml - \
	  --extra test --extra progress --extra cluster --extra qp --extra env --extra orca --extra ci \
	  --python-version 3.11 --python-platform x86_64-manylinux_2_28 --no-header --no-annotate -q -o .venv-lock/pins.txt
	printf 'setuptools>=77\n' | .venv-lock/bin/uv pip compile pyproject.toml - \
	  --extra test --extra progress --extra cluster --extra qp --extra env --extra orca --extra ci \
	  --python-version 3.11 --universal -c .venv-lock/pins.txt --generate-hashes -q \
	  --custom-compile-command 'make lock' -o requirements.lock
	rm -rf .venv-lock

# The newest versions pyproject.toml allows, in a venv of their own; ruff, mypy and the
# suite all run (one failing does not hide the others), after a list of every package that
# differs from the lock, so a failure names what moved.
test-latest:
	rm -rf .venv-latest
	$(PYTHON) -m venv .venv-latest
	.venv-latest/bin/python -m pip install --quiet --upgrade pip
	.venv-latest/bin/python -m pip install --quiet --upgrade -e '.[$(EXTRAS)]'
	.venv-latest/bin/python .ci/lock_drift.py requirements.lock
	status=0; \
	.venv-latest/bin/ruff check . || status=1; \
	.venv-latest/bin/mypy || status=1; \
	.venv-latest/bin/python -m pytest -q -p no:cacheprovider --rectform-records videos || status=1; \
	exit $$status

bench: $(STAMP)
	$(BIN)/rectform bench
	$(BIN)/python benchmarks/bench_render.py

clean:
	rm -rf $(VENV) .venv-latest .venv-lock out
