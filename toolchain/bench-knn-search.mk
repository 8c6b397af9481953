# make bench-knn-search: where scanning a small kd-tree whole beats walking it. For each task and
# model size, planning updates per CPU-second with every tree walked, with every tree scanned
# (trees up to KdTree::kScanLimit points), their ratio, the probe's walk fraction, and what the
# automatic choice (KdTree::choose_search, kScanFraction) takes. The table goes to
# $(BUILD)/bench/knn-search.txt.
#
#   make bench-knn-search                                       ~5 min here
#   KNN_CASES="cartdoublepole:1200 twolink:4000" KNN_ROUNDS=3 KNN_SECONDS=3
KNN_CASES ?=
KNN_ROUNDS ?= 2
KNN_SECONDS ?= 3

.PHONY: bench-knn-search
bench-knn-search: $(BUILD)/bin/learn
	$(Q)$(if $(KNN_CASES),CASES="$(KNN_CASES)") ROUNDS=$(KNN_ROUNDS) SECONDS_EACH=$(KNN_SECONDS) \
	  toolchain/bench_knn_search.sh $(BUILD)
BENCHES += bench-knn-search
