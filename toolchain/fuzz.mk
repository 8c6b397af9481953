# make fuzz: builds a libFuzzer harness for every decoder (wire protocols: boards/*/fuzz/*.cpp,
# hal/fuzz/*.cpp; files and configs: boards/fuzz/*.cpp, firmware_host/*/fuzz/*.cpp; the LWR model's
# promise of no NaN: learner/fuzz/*.cpp) with clang
# (-fsanitize=fuzzer,address,undefined) and runs each for FUZZ_SECONDS on its committed seed
# corpus (<folder>/fuzz/corpus/<harness>/), new inputs going to a scratch corpus under
# $(FUZZ_BUILD). Ends with one line per harness: executions and crashes.
#   make fuzz FUZZ_SECONDS=30      (default 30 s per harness)
#   make fuzz-build                (harnesses only)
#   make fuzz-replay               (each harness once over its committed corpus; part of make test)
FUZZ_SECONDS ?= 30
FUZZ_CXX     ?= clang++
FUZZ_BUILD   := $(BUILD_ROOT)/fuzz
# The build's -march, so that the kd-tree's 8-lane blocks take the same path (not the cross build's:
# the harnesses run here).
FUZZ_FLAGS   := -std=$(CXXSTD) -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
                -fno-omit-frame-pointer -I. -isystem /usr/include/eigen3 -Wall -Wextra -Werror \
                $(if $(filter arm64,$(ARCH)),,$(MARCH))
FUZZ_SRCS    := $(sort $(wildcard boards/fuzz/*.cpp boards/*/fuzz/*.cpp hal/fuzz/*.cpp learner/fuzz/*.cpp \
                                  firmware_host/*/fuzz/*.cpp))
FUZZ_BINS    := $(patsubst %.cpp,$(FUZZ_BUILD)/bin/%,$(notdir $(FUZZ_SRCS)))
# The sources a harness <dir>/fuzz/x.cpp links, all compiled with the fuzzing flags (the g++
# archives cannot be mixed with clang's sanitizer runtime): those its `// fuzz-links:` line names,
# or else the .cpp files directly in <dir>/ (its codec) plus boards/board.cpp for boards/ harnesses
# and rt/*.cpp for hal/ ones. A `// fuzz-max-len: N` line sets its longest input (fuzz_run.sh).
fuzz_dir   = $(patsubst %/fuzz/,%,$(dir $(1)))
fuzz_links = $(shell sed -n 's|^// fuzz-links: *||p' $(1))
fuzz_deps  = $(or $(call fuzz_links,$(1)),$(wildcard $(call fuzz_dir,$(1))/*.cpp) \
             $(if $(filter boards/%,$(1)),boards/board.cpp,$(filter-out $(INTERPOSER_SRC),$(wildcard rt/*.cpp))))

# Every header, since one clang command compiles a harness with its sources (no .d files).
FUZZ_HEADERS := $(shell find rt hal learner boards firmware_host -name '*.hpp' 2>/dev/null)

define FUZZ_RULE
$(FUZZ_BUILD)/bin/$(basename $(notdir $(1))): $(1) $(sort $(call fuzz_deps,$(1))) $(FUZZ_HEADERS)
	@mkdir -p $$(@D)
	@echo "  FUZZCXX $$@"
	$(Q)$(FUZZ_CXX) $(FUZZ_FLAGS) -o $$@ $(1) $(sort $(call fuzz_deps,$(1))) -pthread
endef
$(foreach s,$(FUZZ_SRCS),$(eval $(call FUZZ_RULE,$(s))))

.PHONY: fuzz fuzz-build fuzz-replay
fuzz-build: $(FUZZ_BINS)

fuzz: fuzz-build
	$(Q)toolchain/fuzz_run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS) $(FUZZ_SRCS)

# make test replays every committed corpus (seeds and the inputs that once crashed a harness) after
# the unit suites, and counts one result line per harness; a build failure is one failure.
FUZZ_REPLAY := $(FUZZ_BUILD)/replay.txt
fuzz-replay:
	$(Q)rm -f $(FUZZ_REPLAY); mkdir -p $(dir $(FUZZ_REPLAY))
	$(Q)if $(MAKE) --no-print-directory -j$(NPROC) fuzz-build; then \
	  toolchain/fuzz_replay.sh $(FUZZ_BUILD) $(FUZZ_SRCS) >$(FUZZ_REPLAY); \
	else echo "fuzz-build: 0 passed, 1 failed (the harnesses did not build)" >$(FUZZ_REPLAY); fi
ifeq ($(SAN),)
TEST_AFTER += fuzz-replay
TEST_EXTRA += $(FUZZ_REPLAY)
endif
