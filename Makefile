# thesis-workbook: two commands do everything on a fresh machine.
#   make tables   regenerate every table and figure (BUDGET=smoke|small|full, SEEDS=0,1,2,
#                 ONLY="table_7_1 fig_3_2", JOBS=2, FORCE=1)
#   make test     unit tests + a smoke execution of every registered notebook
#   make lab      JupyterLab on notebooks/ (LAB_ARGS="--ip 0.0.0.0 --no-browser --port 8888")
#   make site     static HTML of a budget's results (BUDGET, OUT): <OUT>/<BUDGET>/site/index.html
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
BUDGET ?= smoke
SEEDS  ?=
ONLY   ?=
JOBS   ?=
FORCE  ?=
LAB_ARGS ?=
# Where torch comes from; elsewhere than these machines: https://download.pytorch.org/whl/cpu
TORCH_INDEX ?=
OUT    ?=
# What the site and its browser test need from Debian (root installs them when missing).
SITE_DEBS := chromium chromium-driver libjs-mathjax

RUN_ARGS := --budget $(BUDGET) $(if $(SEEDS),--seeds $(SEEDS)) $(if $(ONLY),--only $(ONLY)) \
            $(if $(JOBS),--jobs $(JOBS)) $(if $(filter 1 yes true,$(FORCE)),--force) \
            $(if $(OUT),--out $(OUT))

.PHONY: venv data tables test lint lab clean-outputs list site site-deps

# The stamp depends on the pins, so editing environment.txt reinstalls.
$(BIN)/.installed: environment.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q torch==2.13.0 $(if $(TORCH_INDEX),--index-url $(TORCH_INDEX))
	$(BIN)/python -m pip install -q -r environment.txt
	$(BIN)/python -m pip install -q --no-deps pyrvo==0.4.3
	$(BIN)/python -m pip install -q --no-deps -e .
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 >/dev/null
	@# The causal CGLSTM's C++ kernel (~40 s, once); without a compiler it falls back.
	-$(BIN)/python -m thesis_lib.models build
	touch $@

venv: $(BIN)/.installed

# The datasets that can be fetched here (MNIST, Fashion-MNIST; cached in data/cache).
# IMDB and PTB are fetched where a network exists; otherwise their notebooks use labelled
# stand-ins. A failure here is reported, and the notebooks that need the data then say so.
data: venv
	-$(BIN)/python -m thesis_lib.data fetch

tables: venv data
	$(BIN)/python -m thesis_lib.run $(RUN_ARGS)

# The site, from what `make tables` left (nothing is re-run).
site: venv site-deps
	$(BIN)/python -m thesis_lib.site --budget $(BUDGET) --out $(or $(OUT),figures)

# Headless Chromium, its driver and MathJax 2.7, from Debian, when missing.
site-deps:
	@if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null \
	    || ! test -f /usr/share/javascript/mathjax/MathJax.js; then \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -q --no-install-recommends $(SITE_DEBS); fi

list: venv
	$(BIN)/python -m thesis_lib.run --list

test: venv data site-deps
	$(BIN)/python -m ruff check src tests benchmarks scripts notebooks
	$(BIN)/python -m pytest -q $(PYTEST_ARGS)

# JupyterLab refuses to start as root (a container's usual user) without --allow-root.
lab: venv
	$(BIN)/jupyter lab --notebook-dir=notebooks $(if $(filter 0,$(shell id -u)),--allow-root) $(LAB_ARGS)

lint: venv
	$(BIN)/python -m ruff check src tests benchmarks scripts notebooks

clean-outputs:
	rm -rf figures/smoke figures/small figures/full
