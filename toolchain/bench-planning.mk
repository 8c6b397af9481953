# make bench-planning: planning updates per second of DYNA's LWR model (Section III-D) on one
# core, for each task and model sizes 1k/10k/100k transitions: the rate with P = 1 and P = 2
# planning threads (wall clock and per CPU-second), the split of a step (kNN search, regression,
# Q update) and the instruction and mispredicted-branch counts per update from callgrind
# (repeatable on a noisy machine), and from those counts, the rates and a core clock the bench
# times (a chain of dependent adds), instructions per cycle: this VM has no hardware counters.
# The table goes to $(BUILD)/bench/planning.txt, one JSON per figure to $(BUILD)/bench/planning/.
#
#   make bench-planning                                     ~6 min here
#   PLANNING_TASKS="pendulum cartdoublepole" PLANNING_SIZES="10000" PLANNING_SECONDS=2
#   PLANNING_CALLGRIND=0 skips the instruction counts
PLANNING_TASKS ?= pendulum twolink cartdoublepole cartpole
PLANNING_SIZES ?= 1000 10000 100000
PLANNING_SECONDS ?= 2
PLANNING_CALLGRIND ?= 1

.PHONY: bench-planning
bench-planning: $(BUILD)/bin/learn
	$(Q)TASKS="$(PLANNING_TASKS)" SIZES="$(PLANNING_SIZES)" SECONDS_EACH=$(PLANNING_SECONDS) \
	  CALLGRIND=$(PLANNING_CALLGRIND) toolchain/bench_planning.sh $(BUILD)
BENCHES += bench-planning
