# Hexapod-leg Modelica/FMU co-simulation workbench.
#   make simulate   set up (first time), build the FMU, run the default scenario
#   make test       the test suite (builds what it needs first)
#   make fmu        build fmus/*.fmu from modelica/
#   make report     regenerate the study under reports/
#   make bench      benchmarks (print only; never fail)

PY      := .venv/bin/python
STAMP   := .venv/.setup-done
MODELICA_SRC := $(shell find modelica -name '*.mo' -o -name 'package.order')
LEG_FMU := fmus/HexapodLeg.fmu
FMUS    := $(LEG_FMU)

SCENARIO ?= stroke
SIM_ARGS ?=

.PHONY: all setup fmu simulate test report bench clean distclean

all: simulate

setup: $(STAMP)

$(STAMP): requirements.txt constraints.txt tools/setup.sh
	bash tools/setup.sh
	touch $@

fmu: $(FMUS)

$(LEG_FMU): $(MODELICA_SRC) fmus/build_fmu.py | $(STAMP)
	$(PY) fmus/build_fmu.py --model HexapodLeg.Leg --out $@

simulate: $(LEG_FMU)
	$(PY) -m cosim simulate --fmu $(LEG_FMU) --scenario $(SCENARIO) --out reports/simulate $(SIM_ARGS)

test: $(FMUS)
	$(PY) -m pytest -q tests

clean:
	rm -rf reports fmus/build fmus/*.fmu .pytest_cache
	find . -name __pycache__ -prune -exec rm -rf {} +

distclean: clean
	rm -rf .venv
