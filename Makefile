# Two-command set-up: `make demo` and `make test` create .venv with the machine's python3,
# install the pinned dependencies and this package, then run.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.stamp-deps
PKG_STAMP := $(VENV)/.stamp-pkg
PKG_SOURCES := $(shell find mobile_robot_control -name '*.py') setup.py setup.cfg
# Keep the demo's ROS nodes on this machine; the tests set their own domain and middleware
# (test/conftest.py: UDP on 127.0.0.1, no shared memory).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
# Bytecode, and pytest's rewritten test modules, are cached (in __pycache__, ignored by git):
# without the cache every pytest run and every node process a test starts compiled the
# package and the tests afresh (collection alone took 12 s of each pytest run)
unexport PYTHONDONTWRITEBYTECODE

.PHONY: venv test test-fast demo bench lint docs results results-check clean

venv: $(PKG_STAMP)

# The benchmark peers (python-control, scipy) are installed for the tests too: make test
# checks that their results equal ours (test_peers.py); the package itself never imports them.
$(STAMP): requirements.txt requirements-test.txt requirements-lock.txt benchmarks/requirements.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check \
		-r requirements.txt -r requirements-test.txt -r benchmarks/requirements.txt \
		-c requirements-lock.txt
	touch $@

$(PKG_STAMP): $(STAMP) $(PKG_SOURCES)
	# the install writes every executable afresh: none of a renamed entry point is left behind
	rm -rf $(VENV)/lib/mobile_robot_control
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	# setup.cfg puts the executables in lib/mobile_robot_control (where `ros2 run` looks);
	# link them into .venv/bin as well, so that they are on the venv's PATH
	for f in $(VENV)/lib/mobile_robot_control/*; do ln -sf ../lib/mobile_robot_control/$${f##*/} $(VENV)/bin/; done
	# and drop the links of executables that are gone
	find $(VENV)/bin -xtype l -lname '../lib/mobile_robot_control/*' -delete
	touch $@

# first the real-time tests with load-sensitive bounds (marked serial) alone, on a quiet
# machine; then all the rest on two workers (pytest-xdist, one test at a time to whichever is
# free; the tests of a module with a shared set-up on one of them: test/conftest.py); both
# must pass
test: $(PKG_STAMP)
	$(PY) -m pytest -q --durations=10 -m serial test; a=$$?; \
	$(PY) -m pytest -q -n 2 --dist loadgroup --durations=30 -m "not serial and not results" test; b=$$?; \
	test $$a -eq 0 && test $$b -eq 0

test-fast: $(PKG_STAMP)
	$(PY) -m pytest -q -m "not ros and not slow and not results" test

# the pages of docs/results/ (and config/studies/uncertain_tuned.yaml) written afresh
# (about 25 min on 2 cores); results-check writes them into a temporary folder and fails
# where a committed page is not what the code gives today
results: $(PKG_STAMP)
	$(PY) -m mobile_robot_control.analysis.results --out docs/results

results-check: $(PKG_STAMP)
	$(PY) -m pytest -q -m results test/test_results_pages.py

demo: $(PKG_STAMP)
	$(VENV)/bin/demo

# one run writes benchmarks/RESULTS.md whole (<= 20 min on 2 cores); FULL=1 adds the long
# runs (Dask over 100,000 plants: about 70 min more) and the rows without a goal
bench: $(PKG_STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -r benchmarks/requirements.txt
	$(PY) benchmarks/run_all.py $(if $(FULL),--full)

# the generated page of parameter tables (test_readme.py fails when it is out of date)
docs: $(PKG_STAMP)
	$(VENV)/bin/parameter_docs --output docs/parameters.md

lint: $(PKG_STAMP)
	$(PY) -m pytest -q test/test_flake8.py test/test_pep257.py test/test_copyright.py

clean:
	rm -rf $(VENV) build install log runs *.egg-info
