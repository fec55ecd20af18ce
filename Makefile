# Two commands do all the set-up: `make demo` and `make test` each create .venv and install
# the pinned dependencies (constraints.txt) when they are missing or out of date. `make test`
# builds the documentation site first (`make docs`), so CI catches a broken site.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
PYTEST_WORKERS ?= 3

.PHONY: install demo test test-fast bench docs clean

install: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $@

demo: $(STAMP)
	$(BIN)/python examples/demo.py

# The site (mkdocs.yml, docs/) into site/; --strict: a broken link, a missing page or an API
# reference that does not resolve fails the build. The results pages must match the campaigns'
# files (docs/gen_results.py writes them; --check says which are stale).
docs: $(STAMP)
	$(BIN)/python docs/gen_results.py --check
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

test: $(STAMP) docs
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist worksteal --durations=20

test-fast: $(STAMP)  # everything but the tests marked slow
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist worksteal -m "not slow"

bench: $(STAMP)
	$(BIN)/humanoid-crawl bench

clean:
	rm -rf $(VENV) results .pytest_cache site
