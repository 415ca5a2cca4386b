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
# The closed loop as FMUs and as an SSP file (issue 6): controller, trajectory, and the .ssp wiring them to the leg.
CONTROLLER_FMU := fmus/HexapodLegController.fmu
TRAJECTORY_FMU := fmus/HexapodLegStrokeTrajectory.fmu
STROKE_SSP     := fmus/HexapodLegStroke.ssp
FMUS    += $(CONTROLLER_FMU) $(TRAJECTORY_FMU)
# The dynamic leg (issue 4): bodies with mass, gravity, torque-limited servos; same interface as the leg plus torques.
DYN_FMU := fmus/HexapodLegDynamic.fmu
FMUS    += $(DYN_FMU)

SCENARIO ?= stroke
SIM_ARGS ?=

.PHONY: all setup fmu simulate test report bench clean distclean
.PHONY: ssp interfaces

all: simulate

setup: $(STAMP)

$(STAMP): requirements.txt constraints.txt tools/setup.sh
	bash tools/setup.sh
	touch $@

fmu: $(FMUS)

$(LEG_FMU): $(MODELICA_SRC) fmus/build_fmu.py | $(STAMP)
	$(PY) fmus/build_fmu.py --model HexapodLeg.Leg --out $@

$(DYN_FMU): $(MODELICA_SRC) fmus/build_fmu.py | $(STAMP)
	$(PY) fmus/build_fmu.py --model HexapodLeg.LegDynamic --out $@

$(CONTROLLER_FMU): $(MODELICA_SRC) fmus/build_fmu.py | $(STAMP)
	$(PY) fmus/build_fmu.py --model HexapodLeg.Controller --out $@

$(TRAJECTORY_FMU): $(MODELICA_SRC) fmus/build_fmu.py | $(STAMP)
	$(PY) fmus/build_fmu.py --model HexapodLeg.StrokeTrajectory --out $@

# make ssp: the stroke scenario's closed loop, trajectory -> controller -> leg -> controller, as one .ssp.
ssp: $(STROKE_SSP)

$(STROKE_SSP): $(LEG_FMU) $(CONTROLLER_FMU) $(TRAJECTORY_FMU) fmus/build_ssp.py cosim/ssp.py cosim/kinematics.py
	$(PY) fmus/build_ssp.py --out $@

# make interfaces: regenerate fmus/INTERFACES.md (committed) from the built FMUs' modelDescription.xml.
# The dynamic leg (issue 4) is listed whenever it has been built, whether or not FMUS names it yet.
INTERFACE_FMUS = $(FMUS) $(filter-out $(FMUS),$(wildcard fmus/HexapodLegDynamic.fmu))
interfaces: $(FMUS)
	$(PY) -m cosim interfaces --out fmus/INTERFACES.md $(INTERFACE_FMUS)

test: $(STROKE_SSP)

# SIM_FMU=fmus/HexapodLegDynamic.fmu runs the dynamic leg instead (torques.png then too).
SIM_FMU ?= $(LEG_FMU)
simulate: $(SIM_FMU)
	$(PY) -m cosim simulate --fmu $(SIM_FMU) --scenario $(SCENARIO) --out reports/simulate --draw-leg $(SIM_ARGS)

test: $(FMUS)
	$(PY) -m pytest -q tests

# make design: the closed-loop controller's gain K designed on the linearised dynamic leg (issue 5):
# Bode plot, margins, predicted vs co-simulated step, in reports/design/.
.PHONY: design
design: $(DYN_FMU)
	$(PY) -m cosim design --fmu $(DYN_FMU) --out reports/design

# make report [L1=0.05] [L2=0.12] [L3=0.10] [REPORT_ARGS=...]: the study regenerated, reports/report.html and .pdf.
# Lengths not given are the FMU's (0.05, 0.10, 0.10 m).
REPORT_LENGTHS = $(if $(L1)$(L2)$(L3),--lengths $(or $(L1),0.05) $(or $(L2),0.10) $(or $(L3),0.10))
REPORT_ARGS ?=
# Sections 9-10 (issues 4, 5) run the dynamic leg FMU too.
report: $(LEG_FMU) $(DYN_FMU)
	$(PY) -m cosim report --fmu $(LEG_FMU) --dynamic-fmu $(DYN_FMU) --out reports $(REPORT_LENGTHS) $(REPORT_ARGS)

# Benchmarks (bench/run_bench.py): master vs fmpy.simulate_fmu vs the loop in C,
# whole commands, memory. BENCH_ARGS=--quick for a short run.
BENCH_C    := reports/bench/c_loop
BENCH_OUT  ?= reports/bench
BENCH_ARGS ?=

bench: $(LEG_FMU) $(BENCH_C)
	$(PY) bench/run_bench.py --fmu $(LEG_FMU) --c-loop $(BENCH_C) --out $(BENCH_OUT) $(BENCH_ARGS)

# The C limit: the master's closed loop in C, compiled against fmpy's FMI 3 headers.
$(BENCH_C): bench/c_loop.c | $(STAMP)
	@mkdir -p $(@D)
	cc -O2 -Wall -I"$$($(PY) -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')" \
	  -o $@.partial bench/c_loop.c -ldl -lm && mv -f $@.partial $@

clean:
	rm -rf reports fmus/build fmus/*.fmu .pytest_cache
	rm -f fmus/*.ssp
	find . -name __pycache__ -prune -exec rm -rf {} +

distclean: clean
	rm -rf .venv
