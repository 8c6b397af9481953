# make bench-dyna: parallel DYNA with ONE planning thread, real-time-equivalent timing (the
# planners' sustained rate is measured first, by default over one lockstep learning run per task,
# then each run is lockstep with K = rate x control step), DYNA_RUNS runs per task, next to
# Table II's parallel-DYNA (14 threads) and single-threaded-DYNA rows. Table:
# $(BUILD)/bench/dyna.txt; JSON and curves: $(BUILD)/bench/dyna/.
# The budgets are kept just past the paper's rise times. The runs are lockstep, so their curves do
# not depend on the machine's load; DYNA_JOBS runs at a time, one per core by default (more jobs
# than cores make each planner slower per CPU-second, so the table's CPU/s would read high). The
# five rows took 103 min on 2 cores, calibrations included (docs/RESULTS.md, "Learning results").
#
#   make bench-dyna                        10 runs of each of Table II's parallel-DYNA rows: pendulum,
#                                          cart-double-pole, two-link (twolink-grl: the reward as the
#                                          authors' code computes it), cart-pole, and the cart-pole
#                                          with the known reward (cartpole-known)
#   DYNA_TASKS="pendulum cartdoublepole"   a subset (11 min)
#   DYNA_MAX_TIME="cartpole=300"           another budget (defaults: pendulum 40, cartdoublepole 60,
#                                          twolink(-grl) 200, cartpole 600, cartpole-known 150 s)
#   DYNA_CALIBRATE=random-model            K from the planning rate on a model of random-action
#                                          transitions (seconds, not a run) instead of one lockstep run
#                                          of the budget (lockstep-run, the default, and why: bench_dyna.sh;
#                                          at most one job per core)
#   DYNA_CALIBRATE=realtime-run            K from one real-time run of the budget per task (nothing
#                                          else may run meanwhile)
#   DYNA_EXTRA="--plan-in-tests"           more flags for every run
# Empty: toolchain/bench_dyna.sh's defaults, the ones above (jobs: nproc; seed 1).
DYNA_TASKS ?=
DYNA_RUNS ?=
DYNA_JOBS ?=
DYNA_SEED ?=
DYNA_MAX_TIME ?=
DYNA_CALIBRATE ?=
DYNA_EXTRA ?=

.PHONY: bench-dyna
bench-dyna: $(BUILD)/bin/learn
	$(Q)TASKS="$(DYNA_TASKS)" RUNS=$(DYNA_RUNS) JOBS=$(DYNA_JOBS) SEED=$(DYNA_SEED) MAX_TIME="$(DYNA_MAX_TIME)" \
	  CALIBRATE=$(DYNA_CALIBRATE) EXTRA="$(DYNA_EXTRA)" toolchain/bench_dyna.sh $(BUILD)
BENCHES += bench-dyna

# make bench-fig6: Figure 6's data, DYNA rise time against K (lockstep, one planner), learned and
# perfect model, on the pendulum and the cart-double-pole: $(BUILD)/bench/fig6/fig6.dat and fig6.png.
# Not part of `make bench` (42 min on 2 cores). FIG6_KS, FIG6_RUNS, FIG6_MAX_TIME as above.
# Empty: toolchain/fig6_dyna.sh's defaults (K 1000 3000 10000 30000 100000, 3 runs, 45 s and 60 s).
FIG6_KS ?=
FIG6_RUNS ?=
FIG6_MAX_TIME ?=

.PHONY: bench-fig6
bench-fig6: $(BUILD)/bin/learn
	$(Q)KS="$(FIG6_KS)" RUNS=$(FIG6_RUNS) MAX_TIME="$(FIG6_MAX_TIME)" toolchain/fig6_dyna.sh $(BUILD)
