# cstab: every target creates .venv and installs what it needs.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
CSTAB  := $(VENV)/bin/cstab
STAMP  := $(VENV)/.cstab-installed
BUILD  ?= build

.PHONY: demo test bench fuzz clean venv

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

# pytest exits 5 when it collects no test: that is a failure here, not a pass.
test: $(STAMP)
	$(PY) -m pytest -q tests; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "pytest collected no tests" >&2; exit 1; fi; exit $$rc

bench: $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,bench]'
	$(PY) bench/run.py

clean:
	rm -rf $(VENV) $(BUILD) .pytest_cache
