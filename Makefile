# Two commands do everything on a fresh clone:
#   make demo   -- create .venv, install piezostage, reproduce the thesis (report/report.html)
#   make test   -- create .venv, install piezostage with test extras, run the test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-slow lint bench clean clean-cache browser compiler cdeps

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@# an editable install writes no bytecode (pip compiles a normal one); without it every
	@# start compiles the CLI's modules again where PYTHONDONTWRITEBYTECODE is set (70 ms of a
	@# --help): compile them once, as a normal install would
	$(BIN)/python -m compileall -q src >/dev/null
	touch $(STAMP)

demo: $(STAMP) compiler
	$(BIN)/piezostage reproduce --out report

# the controller runtime (src/piezostage/runtime/_c) is C99, compiled on first use: a C compiler
# is a prerequisite (Debian's gcc, with apt-get, as root, when there is no cc)
compiler:
	@command -v cc >/dev/null 2>&1 || { \
	  echo "installing Debian's gcc for the C controller runtime"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc libc6-dev >/dev/null; }

# the runtime's tests build it with gcc and clang; the loop runner's Comedi backend needs
# libcomedi-dev (it is compiled in the tests even without a DAQ board)
cdeps: compiler
	@command -v clang >/dev/null 2>&1 && test -f /usr/include/comedilib.h || { \
	  echo "installing Debian's clang and libcomedi-dev for the C runtime's tests"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq clang libcomedi-dev >/dev/null; }

# the report test drives Debian's Chromium (Playwright's own browser download is not used)
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian's chromium for the report's browser test"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

test: $(STAMP) browser cdeps
	$(BIN)/python -m pytest

test-slow: $(STAMP) cdeps
	$(BIN)/python -m pytest -m slow || [ $$? -eq 5 ]

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench: $(STAMP) cdeps
	for f in benchmarks/*.py; do $(BIN)/python $$f || exit 1; done

clean: clean-cache
	rm -rf $(VENV) report

# numba's cache does not track functions inlined from other modules
clean-cache:
	find src -name '*.nbi' -delete; find src -name '*.nbc' -delete
