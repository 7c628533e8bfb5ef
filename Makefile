# cstab: every target creates .venv and installs what it needs.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
CSTAB  := $(VENV)/bin/cstab
STAMP  := $(VENV)/.cstab-installed
BUILD  ?= build

.PHONY: demo test bench fuzz clean venv cross

venv: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	@mkdir -p $(BUILD)
	$(CSTAB) build rod3 -o $(BUILD)/rod3.h5 --force
	$(CSTAB) inspect $(BUILD)/rod3.h5
	$(CSTAB) eval $(BUILD)/rod3.h5 --q 0.3,0.8,-0.4 --qd 0.5,-1.0,2.0 --qdd 1.0,0.0,-3.0

# The Cortex-M4F cross-compile check needs arm-none-eabi-gcc (Debian: gcc-arm-none-eabi).
cross:
	@command -v arm-none-eabi-gcc >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing gcc-arm-none-eabi for the Cortex-M4F check"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends gcc-arm-none-eabi >/dev/null; \
	  else \
	    echo "note: arm-none-eabi-gcc is missing (apt-get install gcc-arm-none-eabi); its test is skipped" >&2; \
	  fi; }

# pytest exits 5 when it collects no test: that is a failure here, not a pass.
test: $(STAMP) cross
	$(PY) -m pytest -q tests; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "pytest collected no tests" >&2; exit 1; fi; exit $$rc

# A longer, randomized fuzzing run than the one in `make test`.
fuzz: $(STAMP)
	CSTAB_FUZZ_EXAMPLES=$${CSTAB_FUZZ_EXAMPLES:-3000} CSTAB_FUZZ_RANDOM=1 $(PY) -m pytest -q tests/test_fuzz.py

bench: $(STAMP) cross
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,bench]'
	$(PY) bench/run.py

clean:
	rm -rf $(VENV) $(BUILD) .pytest_cache
