# The book's build. `make help` lists the targets; README.md gives the two set-up commands.
SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MPLBACKEND := Agg

# Deterministic pipelines (compared by `make verify`) and benchmark pipelines (timed, not compared).
MANIFESTS := data/manipulator/workspace_manipulator.manifest.json data/fdi/fdi_campaign.manifest.json \
	data/governor/governor_run.manifest.json data/governor/governor_fdi_loop.manifest.json \
	data/ncs/ncs_detection.manifest.json data/replanning/replanning_study.manifest.json \
	data/mpcc/mpcc_testbed.manifest.json data/governor/governor_proofs.manifest.json
# Run by `make pipelines` but not compared: SCIP stops one step at its wall-clock time limit, so
# its bounds there depend on the machine's speed.
UNVERIFIED_MANIFESTS := data/governor/governor_baselines.manifest.json
BENCH_MANIFESTS := data/manipulator/bench_manipulator.manifest.json data/fdi/bench_rpi.manifest.json \
	data/campaign/bench_campaign.manifest.json data/governor/bench_governor.manifest.json \
	data/replanning/bench_replanning.manifest.json
# Mutation testing of the library (issue 20): about an hour on 2 cores, so neither `make test` nor
# `make pipelines` runs it; the mutation appendix reports it as measured at the library state it
# records (`make mutate`).
MUTATION_MANIFEST := data/mutation/mutation.manifest.json
# Campaigns run on a local dask.distributed cluster, or on the scheduler given here
# (`make pipelines DASK_SCHEDULER=tcp://host:8786`; `sync` runs them in process).
DASK_SCHEDULER ?=
export FTCBOOK_DASK_SCHEDULER := $(DASK_SCHEDULER)

.PHONY: help book test lint browser pipelines bench mutate verify clean distclean FORCE

help:  ## list the targets
	@grep -E '^[a-z]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 12

$(STAMP): environment-requirements.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment-requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

# A pipeline re-runs when its manifest is stale: an input changed (its script, a library module
# it imports, an artifact it read), the import graph reaches a file the manifest lacks, the
# package versions changed, or one of its artifacts is missing or edited. File times say nothing
# (on a fresh clone they are all equal), so every manifest's check runs (FORCE) and decides.
.SECONDEXPANSION:
data/%.manifest.json: pipelines/$$(notdir $$*).py $(STAMP) FORCE
	@if $(PY) -m ftcbook.book.manifest stale $@; then \
	  $(PY) pipelines/$(notdir $*).py --out $(dir $@); \
	else echo "$@: up to date"; fi

FORCE:

# Pipelines that read another's artifacts run after it (`python -m ftcbook.book.manifest deps
# data/*/*.manifest.json` prints these rules; tests/book/test_staleness.py checks they agree).
data/governor/governor_fdi_loop.manifest.json: data/governor/governor_run.manifest.json
data/governor/governor_baselines.manifest.json: data/governor/governor_run.manifest.json
data/governor/bench_governor.manifest.json: data/governor/governor_run.manifest.json
data/governor/governor_proofs.manifest.json: data/governor/governor_run.manifest.json

book: $(STAMP) pipelines  ## create .venv if needed, run changed pipelines, execute and render the book
	$(PY) -m ftcbook.book.build --out build/html

test: $(STAMP) lint browser  ## lint, library unit tests, one test per chapter, pages in Chromium
	$(PY) -m pytest -q tests

# The browser test drives Debian's Chromium through its ChromeDriver (no downloaded browsers).
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
browser:  ## install Debian's chromium and chromium-driver if they are missing
	@if [ -x /usr/bin/chromium ] && [ -x /usr/bin/chromedriver ]; then :; else \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	  $(SUDO) apt-get install -y -qq chromium chromium-driver >/dev/null; fi

lint: $(STAMP)  ## ruff on the library, chapters, pipelines and tests
	$(VENV)/bin/ruff check lib chapters pipelines tests

pipelines: $(MANIFESTS) $(UNVERIFIED_MANIFESTS) $(BENCH_MANIFESTS)  ## run the pipelines whose inputs changed

bench: $(STAMP)  ## re-run every benchmark pipeline now (the book's own build time last)
	$(PY) pipelines/bench_manipulator.py --out data/manipulator
	$(PY) pipelines/bench_rpi.py --out data/fdi
	$(PY) pipelines/bench_campaign.py --out data/campaign
	$(PY) pipelines/bench_governor.py --out data/governor
	$(PY) pipelines/bench_replanning.py --out data/replanning
	$(PY) pipelines/bench_book.py --out data/book

mutate: $(STAMP)  ## mutation testing of the library: a seeded sample per module, about an hour
	nice -n 19 $(PY) pipelines/mutation.py --out $(dir $(MUTATION_MANIFEST))

verify: $(STAMP)  ## re-run the deterministic pipelines into a temp dir and compare with the manifests
	@tmp=$$(mktemp -d); status=0; \
	for m in $(MANIFESTS); do \
	  name=$$(basename $$m .manifest.json); \
	  FTCBOOK_CAMPAIGN_STORE=$$tmp/store $(PY) pipelines/$$name.py --out $$tmp/$$name \
	    >/dev/null || status=1; \
	  $(PY) -m ftcbook.book.manifest compare $$m $$tmp/$$name/$$name.manifest.json || status=1; \
	done; rm -rf $$tmp; exit $$status

clean:  ## remove the rendered book and caches (keeps .venv and data/)
	rm -rf build .pytest_cache .ruff_cache
	find . -name __pycache__ -not -path './$(VENV)/*' -prune -exec rm -rf {} +

distclean: clean  ## also remove .venv
	rm -rf $(VENV)
