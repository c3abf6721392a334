# wcsph: make run | test | test-quick | bench | serve | setup
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out/cavity

.PHONY: setup run test test-quick bench serve clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

run: $(STAMP)
	$(BIN)/mpiexec -n 2 $(BIN)/wcsph run cavity --out $(OUT)

test: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/python -m pytest -p no:cacheprovider

test-quick: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/python -m pytest -m "not slow"

bench: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/wcsph bench
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/python -m solver.app.bench mpi 300 50
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/python -m solver.app.bench re100

serve: $(STAMP)
	$(BIN)/wcsph serve

clean:
	rm -rf out build *.egg-info
