# make bench-dyna: parallel DYNA with ONE planning thread, real-time-equivalent timing (the
# planners' sustained rate is measured first, then each run is lockstep with K = rate x control
# step), DYNA_RUNS runs per task, next to Table II's parallel-DYNA (14 threads) and
# single-threaded-DYNA rows. Table: $(BUILD)/bench/dyna.txt; JSON and curves: $(BUILD)/bench/dyna/.
# A run takes about its simulated time in wall-clock time on one free core (that is what
# real-time-equivalent means), so the budgets below are kept just past the paper's rise times.
#
#   make bench-dyna                                   10 runs each of pendulum and cart-double-pole
#   DYNA_TASKS="pendulum cartdoublepole twolink cartpole" DYNA_RUNS=10 DYNA_JOBS=1
#   DYNA_MAX_TIME="pendulum=40 cartdoublepole=60 twolink=200 cartpole=600"
#   DYNA_EXTRA="--calibrate realtime-run"   K from one real-time run of the budget per task instead
#                                           (as long as the budget; nothing else may run meanwhile)
#   DYNA_EXTRA="--calibrate lockstep-run"   K from the planning rate per CPU-second of one lockstep
#                                           run of the budget per task (as long; at most one job per core)
DYNA_TASKS ?= pendulum cartdoublepole
DYNA_RUNS ?= 10
DYNA_JOBS ?= 1
DYNA_SEED ?= 1
DYNA_MAX_TIME ?=
DYNA_EXTRA ?=

.PHONY: bench-dyna
bench-dyna: $(BUILD)/bin/learn
	$(Q)TASKS="$(DYNA_TASKS)" RUNS=$(DYNA_RUNS) JOBS=$(DYNA_JOBS) SEED=$(DYNA_SEED) MAX_TIME="$(DYNA_MAX_TIME)" \
	  EXTRA="$(DYNA_EXTRA)" toolchain/bench_dyna.sh $(BUILD)
BENCHES += bench-dyna
