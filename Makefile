# Hexapod-leg Modelica/FMU co-simulation workbench.
#   make simulate   set up (first time), build the FMU, run the default scenario
#   make test       the test suite (builds what it needs first)
#   make setup      .venv with pinned packages and rumoca (first time: ~20 min, compiles rumoca)
#   make fmu        build every fmus/*.fmu (FMI 3.0) and fmus/fmi2/*.fmu (FMI 2.0) from modelica/ (the list:
#                   cosim/tables.py, via fmus/fmus.mk)
#   make generate   write cosim/tables.py into C, Modelica and make (committed; tests/test_generate.py checks)
#   make ssp        the stroke's closed loop (fmus/HexapodLegStroke.ssp) and the walking hexapod
#                   (fmus/HexapodTripod.ssp); their FMI 2.0 variants in fmus/fmi2/
#   make report     regenerate the study: reports/report.html and .pdf
#   make design     gain design of the closed-loop controller: reports/design/
#   make bench      benchmarks: reports/bench/ (print only; never fail)
#   make interfaces regenerate fmus/INTERFACES.md from the built FMUs
#   make walk       the hexapod walking (six leg FMU instances): reports/walk/
#   make urdf       the hexapod as URDF: reports/hexapod.urdf
#   make sweep      a design sweep on a local Dask cluster of 2 workers: reports/sweep/
#   make payload    largest body mass the servos carry, tripod and wave gait: reports/payload/ (~30 s)
#   make lint       ruff check and the import layers (pyproject.toml)
#   make mutants    mutation testing (mutmut) of the modules that give the answers, one at a time: mutants/scores.md
#                   (MODULE=payload_criterion for one; not part of make test; minutes a module)

PY      := .venv/bin/python
STAMP   := .venv/.setup-done
MODELICA_SRC := $(shell find modelica -name '*.mo' -o -name 'package.order')

# The FMUs and the Modelica class of each: FMUS and MODEL.<fmu>, generated from cosim.tables.FMUS.
include fmus/fmus.mk
# The ones the rules below use by role.
LEG_FMU        := fmus/HexapodLeg.fmu
DYN_FMU        := fmus/HexapodLegDynamic.fmu
CONTROLLER_FMU := fmus/HexapodLegController.fmu
TRAJECTORY_FMU := fmus/HexapodLegStrokeTrajectory.fmu
GAIT_FMU       := fmus/HexapodLegGait.fmu
CLOSED_FMU     := fmus/HexapodLegClosedController.fmu
STROKE_SSP     := fmus/HexapodLegStroke.ssp
TRIPOD_SSP     := fmus/HexapodTripod.ssp
STROKE_SSP2    := fmus/fmi2/HexapodLegStroke.ssp
TRIPOD_SSP2    := fmus/fmi2/HexapodTripod.ssp

# make simulate [SCENARIO=step] [SIM_FMU=fmus/HexapodLegDynamic.fmu] [SIM_ARGS="--speed 10"]
SCENARIO ?= stroke
SIM_FMU  ?= $(LEG_FMU)
SIM_ARGS ?=

# make report [L1=...] [L2=0.12] [L3=...] [REPORT_ARGS=...]; lengths not given are the study's (STUDY_L1..3, fmus/fmus.mk).
REPORT_LENGTHS = $(if $(L1)$(L2)$(L3),--lengths $(or $(L1),$(STUDY_L1)) $(or $(L2),$(STUDY_L2)) $(or $(L3),$(STUDY_L3)))
REPORT_ARGS ?=

# make bench [BENCH_ARGS=--quick]
BENCH_C    := reports/bench/c_loop
BENCH_OUT  ?= reports/bench
BENCH_ARGS ?=

# make walk [GAIT=wave] [WALK_FMU=fmus/HexapodLegDynamic.fmu] [WALK_ARGS="--speed 40 --yaw-rate 5"]
GAIT     ?= tripod
WALK_FMU ?= $(LEG_FMU)
WALK_ARGS ?=

# make payload [PAYLOAD_GAITS="tripod ripple"] [PAYLOAD_ARGS="--speed 20"]; one walk cycle per evaluation.
PAYLOAD_GAITS ?= tripod wave
PAYLOAD_ARGS  ?=

# make mutants [MODULE=payload_criterion] (the modules: python tools/mutants.py --list)
MODULE ?=

# make sweep [SWEEP=sweeps/leg_lengths.toml] [SWEEP_ARGS=...]
SWEEP ?= sweeps/hexapod_payload.toml
SWEEP_ARGS ?=

.PHONY: all setup generate fmu ssp simulate test report design bench interfaces walk urdf payload sweep lint mutants clean distclean

all: simulate

setup: $(STAMP)

$(STAMP): requirements.txt constraints.txt tools/setup.sh
	bash tools/setup.sh
	touch $@

# The generated files are committed: a clone builds without this step, and `make fmu` rebuilds an FMU
# only when a Modelica source it reads changed (generate rewrites only the files whose text changes).
generate:
	$(PY) tools/generate.py

fmu: $(FMUS) $(FMUS2)

# One rule builds them all, each from its MODEL.<fmu> (fmus/fmus.mk).
# Order-only on the set-up: a new pin updates .venv but does not rebuild the FMUs.
$(FMUS): $(MODELICA_SRC) fmus/build_fmu.py fmus/fmus.mk | $(STAMP)
	$(PY) fmus/build_fmu.py --model $(MODEL.$@) --integrator $(INTEGRATOR.$@) --out $@

# The FMI 2.0 builds: rumoca's fmi2 output repaired (fmus/fmi2_repair.py, docs/exchange.md) and checked.
$(FMUS2): $(MODELICA_SRC) fmus/build_fmu.py fmus/fmus.mk fmus/fmi2_repair.py cosim/exchange/libcosim.py | $(STAMP)
	$(PY) fmus/build_fmu.py --model $(MODEL.$@) --integrator $(INTEGRATOR.$@) --fmi 2 --out $@

ssp: $(STROKE_SSP) $(TRIPOD_SSP) $(STROKE_SSP2) $(TRIPOD_SSP2)

$(STROKE_SSP): $(LEG_FMU) $(CONTROLLER_FMU) $(TRAJECTORY_FMU) fmus/build_ssp.py cosim/exchange/ssp.py cosim/leg/kinematics.py
	$(PY) fmus/build_ssp.py --out $@

# The same two systems of FMI 2.0 FMUs (fmus/fmi2/; libcosim runs FMI 2 only).
$(STROKE_SSP2): $(LEG_FMU:fmus/%=fmus/fmi2/%) $(CONTROLLER_FMU:fmus/%=fmus/fmi2/%) $(TRAJECTORY_FMU:fmus/%=fmus/fmi2/%) fmus/build_ssp.py cosim/exchange/ssp.py cosim/leg/kinematics.py
	$(PY) fmus/build_ssp.py --fmi 2 --out $@

$(TRIPOD_SSP2): $(LEG_FMU:fmus/%=fmus/fmi2/%) $(GAIT_FMU:fmus/%=fmus/fmi2/%) $(CLOSED_FMU:fmus/%=fmus/fmi2/%) fmus/build_ssp.py cosim/exchange/ssp.py cosim/tables.py cosim/hexapod/gait.py cosim/hexapod/robot.py cosim/hexapod/robots/default.toml
	$(PY) fmus/build_ssp.py --fmi 2 --system tripod --out $@

# The walking hexapod as one system: gait -> six controllers -> six legs -> controllers.
$(TRIPOD_SSP): $(LEG_FMU) $(GAIT_FMU) $(CLOSED_FMU) fmus/build_ssp.py cosim/exchange/ssp.py cosim/tables.py cosim/hexapod/gait.py cosim/hexapod/robot.py cosim/hexapod/robots/default.toml
	$(PY) fmus/build_ssp.py --system tripod --out $@

# three.js, the 3D viewer's drawing library (walk.html, leg.html, the report's viewer): `npm pack` of one
# pinned version into cosim/figures/vendor/three/ (git-ignored), never from a CDN (tools/vendor_three.sh).
THREE_JS := cosim/figures/vendor/three/package.json
$(THREE_JS): tools/vendor_three.sh
	bash tools/vendor_three.sh
	touch $@

simulate: $(STAMP) $(SIM_FMU) $(THREE_JS)
	$(PY) -m cosim simulate --fmu $(SIM_FMU) --scenario $(SCENARIO) --out reports/simulate --draw-leg $(SIM_ARGS)

test: $(STAMP) $(THREE_JS) $(FMUS) $(FMUS2) $(STROKE_SSP) $(TRIPOD_SSP) $(STROKE_SSP2) $(TRIPOD_SSP2)
	$(PY) -m pytest -q tests

walk: $(STAMP) $(WALK_FMU) $(THREE_JS)
	$(PY) -m cosim walk --fmu $(WALK_FMU) --gait $(GAIT) --out reports/walk $(WALK_ARGS)

urdf: $(STAMP) $(DYN_FMU)
	$(PY) -m cosim urdf --dynamic-fmu $(DYN_FMU) --out reports/hexapod.urdf

# Each gait's search is a dozen one-cycle dynamic walks (bisection to 1 % or 10 g).
payload: $(STAMP) $(DYN_FMU)
	@for g in $(PAYLOAD_GAITS); do \
	  $(PY) -m cosim payload --fmu $(DYN_FMU) --gait $$g --out reports/payload/$$g $(PAYLOAD_ARGS) || exit $$?; \
	done

sweep: $(STAMP) $(LEG_FMU) $(DYN_FMU)
	$(PY) -m cosim sweep $(SWEEP) --out reports/sweep --workers 2 $(SWEEP_ARGS)

# One module after the other, one process (mutmut --max-children 1); each in mutants/MODULE/ (git-ignored).
mutants: $(STAMP) $(FMUS)
	$(PY) tools/mutants.py $(MODULE)

# ruff, then the packages' layers (pyproject.toml's import-linter contract; docs/architecture.md).
lint: $(STAMP)
	$(PY) -m ruff check cosim tests bench fmus tools
	.venv/bin/lint-imports

# Sections 9-10 of the report run the dynamic leg too, section 12 the dynamic robot (its searches: minutes).
report: $(STAMP) $(LEG_FMU) $(DYN_FMU) fmus/HexapodRobotDynamic.fmu $(THREE_JS)
	$(PY) -m cosim report --fmu $(LEG_FMU) --dynamic-fmu $(DYN_FMU) --out reports $(REPORT_LENGTHS) $(REPORT_ARGS)

design: $(STAMP) $(DYN_FMU)
	$(PY) -m cosim design --fmu $(DYN_FMU) --out reports/design

bench: $(STAMP) $(LEG_FMU) fmus/HexapodRobotDynamic.fmu $(BENCH_C) $(THREE_JS)
	$(PY) bench/run_bench.py --fmu $(LEG_FMU) --c-loop $(BENCH_C) --out $(BENCH_OUT) $(BENCH_ARGS)
	$(PY) bench/sweep_bench.py --fmu $(LEG_FMU) --json $(BENCH_OUT)/sweep_bench.json $(filter --quick,$(BENCH_ARGS))

# The C limit of make bench: the master's loop in C, compiled against fmpy's FMI 3 headers.
$(BENCH_C): bench/c_loop.c | $(STAMP)
	@mkdir -p $(@D)
	cc -O2 -Wall -I"$$($(PY) -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')" \
	  -o $@.partial bench/c_loop.c -ldl -lm && mv -f $@.partial $@

interfaces: $(FMUS)
	$(PY) -m cosim interfaces --out fmus/INTERFACES.md $(FMUS)

clean:
	rm -rf reports fmus/build fmus/*.fmu fmus/*.ssp fmus/fmi2 .pytest_cache mutants
	find . -name __pycache__ -prune -exec rm -rf {} +

distclean: clean
	rm -rf .venv
