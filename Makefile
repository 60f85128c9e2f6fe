# Robotopia — the two commands a newcomer needs are `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
PEERS  := .venv-peers
PEERS_STAMP := $(PEERS)/.installed

.PHONY: install demo test test-fast lint bench bench-quick bench-coordination-quick clean

# The environment is (re)built when pyproject.toml changes.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

# The centralised/distributed (PRP) scenario, headless and lock-step; the runner's exit status is make's.
DEMO_OUT := runs/demo
demo: $(STAMP)
	@status=0; $(BIN)/python launch.py run prp --out $(DEMO_OUT) || status=$$?; \
	echo "demo outputs in $(DEMO_OUT)/: report.json, trajectories.png, run.rrd (view it: rerun $(DEMO_OUT)/run.rrd), logs/"; \
	exit $$status

# Two workers: lock-step runs are the same however loaded the machine is, and end-to-end tests wait on
# process start-ups and handshakes (measured on 2 cores: 11 min 14 s, against 14 min 3 s on one).
test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2

# ruff on the whole tree; mypy on the typed layers (control/, coordination/, world/, agents/: see pyproject.toml).
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy

# The quick loop while editing: the tests that start no process, on both cores (about 30 s here).
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 -m 'not slow and not process'

# The peers of the bus benchmark (mango-agents, SPADE) live in their own environment,
# installed only for `make bench`, so that they never leak into the project's.
$(PEERS_STAMP): bench/peers/requirements.txt
	test -x $(PEERS)/bin/python || $(PYTHON) -m venv $(PEERS)
	$(PEERS)/bin/python -m pip install -q --disable-pip-version-check -r bench/peers/requirements.txt
	touch $(PEERS_STAMP)

bench: $(STAMP) $(PEERS_STAMP)
	$(BIN)/python bench/bus.py --peers-python $(PEERS)/bin/python
	$(BIN)/python bench/presence.py
	$(BIN)/python bench/roles.py --suite
	$(BIN)/python bench/world.py --suite
	$(BIN)/python bench/planner.py
	$(BIN)/python bench/supervision.py
	$(BIN)/python bench/wire.py
	$(BIN)/python bench/coordination.py --peers-python $(PEERS)/bin/python
	$(BIN)/python bench/coordination.py --peers-python $(PEERS)/bin/python --no-solver \
		--kinds swap,crossing --sizes 6,8 --seeds 3 --people 2 --no-give-way
	$(BIN)/python bench/coordination.py --peers-python $(PEERS)/bin/python --no-solver \
		--kinds crossing,swap,warehouse --sizes 8,16 --seeds 2 --unexpected 2

bench-quick: $(STAMP) $(PEERS_STAMP)
	$(BIN)/python bench/bus.py --quick --peers-python $(PEERS)/bin/python
	$(BIN)/python bench/presence.py --trials 2

# Our coordination end to end against ORCA (RVO2, in .venv-peers) and the lower bound, N = 8, one seed.
bench-coordination-quick: $(STAMP) $(PEERS_STAMP)
	$(BIN)/python bench/coordination.py --quick --peers-python $(PEERS)/bin/python

clean:
	rm -rf $(VENV) $(PEERS) .pytest_cache .hypothesis *.egg-info
