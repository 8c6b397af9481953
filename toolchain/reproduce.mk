# `make reproduce`: Table II, Figure 6 and Figure 7 of the paper (issue 5), locally under GNU
# parallel, then `learn report` into docs/RESULTS.md (marked section) and docs/figures/*.png.
#   RUNS=   runs per cell (default the paper's 25)      JOBS=  parallel runs (default 2)
#   REPRO_DIR= result folder (default results/table2)    PLAN_ARGS= extra `learn plan` arguments
#   NOTE=   a line shown above the table (say what was reduced)
# Resumable: re-running skips finished runs. `make reproduce-reduced`: the reduced sweep recorded
# in docs/RESULTS.md (2 runs per cell, the four tasks, capped simulated time).
RUNS ?= 25
JOBS ?= 2
REPRO_DIR ?= results/table2
PLAN_ARGS ?=
NOTE ?=

.PHONY: reproduce reproduce-reduced reproduce-check
reproduce: $(BUILD)/bin/learn
	LEARN=$(BUILD)/bin/learn DIR=$(REPRO_DIR) RUNS=$(RUNS) JOBS=$(JOBS) NOTE="$(NOTE)" \
	    toolchain/reproduce.sh $(PLAN_ARGS)

# Three stages into one folder, because a budget cap is per row, not per task (re-running any
# stage skips its finished runs; each stage regenerates the report from every result so far).
REDUCED_DIR := results/table2-reduced
REDUCED_NOTE := Reduced reproduction: 2 runs per cell (3 per Figure 6 point), 1 planning thread, on a 2-core machine; simulated time capped per task: pendulum and cart-double-pole 60 s (LLFQI and single-threaded DYNA 120 s), two-link 200 s (reward as the authors' code: twolink-grl), cart-pole 300 s (known reward 150 s); SARSA the task budget
REDUCED_STAGES := \
    "--rows sarsa,dyna,llfqi,dyna-single,sogp,dyna-mean,dyna-current,dyna-random,dyna-known,fig6 --tasks pendulum,cartdoublepole --fig6-k 100,1000,3000,10000 --fig6-runs 3 --max-time 60,llfqi=120,dyna-single=120,sarsa=default" \
    "--rows sarsa,dyna,dyna-mean,dyna-current,dyna-random,dyna-known,llfqi,dyna-single --tasks twolink --max-time 200,sarsa=default" \
    "--rows sarsa,dyna,dyna-known,llfqi,dyna-single --tasks cartpole --max-time 300,dyna-known=150,sarsa=default"
reproduce-reduced: $(BUILD)/bin/learn
	@for stage in $(REDUCED_STAGES); do \
	    LEARN=$(BUILD)/bin/learn DIR=$(REDUCED_DIR) RUNS=2 JOBS=$(JOBS) NOTE="$(REDUCED_NOTE)" \
	        NOTES_FILE=docs/table2-reduced-notes.md \
	        COMMAND="make reproduce-reduced JOBS=$(JOBS) (stages: toolchain/reproduce.mk)" \
	        toolchain/reproduce.sh $$stage || exit $$?; \
	done

# The GNU parallel path on a tiny plan (3 very short runs), into a scratch folder.
reproduce-check: $(BUILD)/bin/learn
	rm -rf $(BUILD)/reproduce-check
	LEARN=$(BUILD)/bin/learn DIR=$(BUILD)/reproduce-check RUNS=1 JOBS=2 PROGRESS_EVERY=5 \
	    MD=$(BUILD)/reproduce-check/RESULTS.md FIGURES=$(BUILD)/reproduce-check/figures \
	    toolchain/reproduce.sh --rows sarsa,fig6-lwr-K10 --fig6-k 10 --tasks pendulum --max-time 20
	test -s $(BUILD)/reproduce-check/RESULTS.md && test -s $(BUILD)/reproduce-check/figures/table2-fig7-pendulum.png
	@echo "reproduce-check: ok"
