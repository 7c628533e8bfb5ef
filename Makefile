# cstab: every target creates .venv and installs what it needs.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
CSTAB  := $(VENV)/bin/cstab
STAMP  := $(VENV)/.cstab-installed
BUILD  ?= build

.PHONY: demo test bench fuzz clean venv cross firmware readme

venv: $(STAMP)

# Bytecode is written as modules are first imported, into the venv's own folders: pip's
# compiling all of the dependencies' ~4,900 files first (--no-compile skips it) took a third of
# the install, and a shell that sets PYTHONDONTWRITEBYTECODE would make every command compile
# its imports again (4 s to 11 s a process), so no target here inherits it.
unexport PYTHONDONTWRITEBYTECODE

# uv (a package installer) unpacks the ~1.5 GB of wheels (Pinocchio's, CasADi's) in parallel: 13-20 s
# where pip takes 45-60 s. Where uv cannot be installed or cannot install the project, pip does it.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	{ $(PY) -m pip install --quiet --disable-pip-version-check --no-compile uv && \
	  $(PY) -m uv pip install --quiet --python $(PY) -e '.[test]'; } || \
	$(PY) -m pip install --quiet --disable-pip-version-check --no-compile -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	@mkdir -p $(BUILD)
	$(CSTAB) build rod3 -o $(BUILD)/rod3.h5 --force
	$(CSTAB) inspect $(BUILD)/rod3.h5
	$(CSTAB) eval $(BUILD)/rod3.h5 --q 0.3,0.8,-0.4 --qd 0.5,-1.0,2.0 --qdd 1.0,0.0,-3.0

# The Cortex-M4F checks need arm-none-eabi-gcc and qemu-system-arm (Debian: gcc-arm-none-eabi,
# libnewlib-arm-none-eabi, qemu-system-arm); installed here where we are root, else their tests skip.
FIRMWARE_TOOLS := arm-none-eabi-gcc qemu-system-arm
cross:
	@missing=""; for t in $(FIRMWARE_TOOLS); do command -v $$t >/dev/null 2>&1 || missing="$$missing $$t"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing gcc-arm-none-eabi, libnewlib-arm-none-eabi and qemu-system-arm for the Cortex-M4F checks"; \
	    apt-get -o DPkg::Lock::Timeout=600 update -qq && DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 \
	      install -y -qq --no-install-recommends \
	      gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm >/dev/null; \
	  else \
	    echo "note:$$missing missing (apt-get install gcc-arm-none-eabi qemu-system-arm); their tests are skipped" >&2; \
	  fi; fi

# Every command line of the README's Use section, run as written.
readme: $(STAMP)
	CSTAB_README=1 $(PY) -m pytest -q tests/test_readme.py

# UR5 headers at 1% in float, one per form, run on an emulated Cortex-M4F against the host.
firmware: $(STAMP) cross
	$(PY) -m cstab.analysis.firmware ur5 --max-error 1%
	$(PY) -m cstab.analysis.firmware ur5 --max-error 1% --target cortex-m3 --real fixed32
	$(PY) -m cstab.analysis.firmware ur5 --max-error 1% --target cortex-m3 --real float

# pytest exits 5 when it collects no test: that is a failure here, not a pass. Two workers
# (CI has two cores): about 2 minutes instead of 3.
test: $(STAMP) cross
	$(PY) -m pytest -q -n 2 --dist loadgroup tests; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "pytest collected no tests" >&2; exit 1; fi; exit $$rc

# A longer, randomized fuzzing run than the one in `make test`: the URDF fuzzers, 100 random
# robots (tests/random_robots.py) instead of 10, and every robot `cstab robots` lists at 0.1%, 1% and 5%.
fuzz: $(STAMP)
	CSTAB_FUZZ_EXAMPLES=$${CSTAB_FUZZ_EXAMPLES:-3000} CSTAB_FUZZ_RANDOM=1 $(PY) -m pytest -q tests/test_fuzz.py
	CSTAB_RANDOM_ROBOTS=$${CSTAB_RANDOM_ROBOTS:-100} CSTAB_LISTED_ROBOTS=1 $(PY) -m pytest -q -rs -n 2 --dist loadgroup \
	  tests/test_random_robots.py tests/test_listed_robots.py

bench: $(STAMP) cross
	$(PY) -m pip install --quiet --disable-pip-version-check --no-compile -e '.[test,bench]'
	$(PY) bench/run.py

clean:
	rm -rf $(VENV) $(BUILD) .pytest_cache
