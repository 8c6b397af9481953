# rtdyna: one Makefile for the whole tree.
#
#   make              programs into build/bin/
#   make test         installs missing Debian packages, builds and runs every suite,
#                     ends with "tests: N passed, M failed"
#   make run          the main job (see README.md)
#   make bench        every benchmark (bench-* targets live in toolchain/*.mk)
#   make deps | clean | install PREFIX=... DESTDIR=...
#
# Options: ARCH=x86-64-v3 (any -march value, or arm64 for the cross build; a non-default value
#          builds into build/march-ARCH/), CXXSTD=c++20,
#          SAN=address,undefined | SAN=thread (separate build folders), V=1 for full commands.

ARCH    ?= x86-64-v3
CXXSTD  ?= c++20
SAN     ?=
PREFIX  ?= /usr/local
DESTDIR ?=
NPROC   := $(shell nproc 2>/dev/null || echo 2)
BUILD_ROOT ?= build

comma := ,
ifeq ($(ARCH),arm64)
  CROSS   := aarch64-linux-gnu-
  MARCH   := -march=armv8-a
  BUILD   := $(BUILD_ROOT)/arm64
else
  CROSS   :=
  MARCH   := -march=$(ARCH)
  # Another -march gets its own folder, as SAN= does: make tracks no flags, so sharing build/
  # would link objects of two -march values together.
  BUILD   := $(BUILD_ROOT)$(if $(filter-out x86-64-v3,$(ARCH)),/march-$(ARCH))
endif
ifneq ($(SAN),)
  BUILD    := $(BUILD)/san-$(subst $(comma),-,$(SAN))
  SANFLAGS := -fsanitize=$(SAN) -fno-omit-frame-pointer
  ifneq ($(findstring undefined,$(SAN)),)
    SANFLAGS += -fno-sanitize-recover=undefined
  endif
endif

CXX      := $(CROSS)g++
AR       := $(CROSS)ar
# One -march for every translation unit: Eigen's fixed-size alignment depends on it. So no call
# crosses two vector ABIs, and -Wno-psabi silences GCC's warning that they differ (at
# -march=x86-64 it stopped kd_tree.hpp's 8-lane blocks, which pass AVX-wide vectors by value).
# With AVX-512 (ARCH=x86-64-v4 or native here), GCC 12's own intrinsics headers trip
# -Wuninitialized: their undefined vectors are initialised from themselves (__Y = __Y), which
# Eigen's 512-bit products inline (llfqi.cpp). A false alarm of the compiler's headers, so those two
# warnings are off for such a -march, and only for it.
ifneq ($(filter-out x86-64-v3 arm64,$(ARCH)),)
  AVX512_WARN := $(if $(shell $(CXX) $(MARCH) -dM -E -x c++ /dev/null 2>/dev/null | grep __AVX512F__),\
                   -Wno-uninitialized -Wno-maybe-uninitialized)
endif
CPPFLAGS := -I. -isystem /usr/include/eigen3 -MMD -MP $(EXTRA_CPPFLAGS)
CXXFLAGS := -std=$(CXXSTD) $(MARCH) -O2 -g -pthread -Wall -Wextra -Werror -Wno-psabi $(AVX512_WARN) $(SANFLAGS) $(EXTRA_CXXFLAGS)
LDFLAGS  := -pthread $(SANFLAGS) $(EXTRA_LDFLAGS)
CPPUTEST_CFLAGS := $(shell pkg-config --cflags cpputest 2>/dev/null)
CPPUTEST_LIBS   := -lCppUTestExt -lCppUTest

ifeq ($(V),1)
  Q :=
else
  Q := @
endif

# Libraries, lowest first. A library is every .cpp under its folder, except fuzz harnesses and
# the allocation interposer (which must be linked explicitly, never picked from an archive).
LIBDIRS := rt hal learner boards firmware_host/common
INTERPOSER_SRC := rt/alloc_interposer.cpp
lib_srcs = $(filter-out $(INTERPOSER_SRC),$(shell find $(1) -name '*.cpp' -not -path '*/fuzz/*' 2>/dev/null))
lib_name = $(subst /,_,$(1))
lib_file = $(BUILD)/lib/lib$(call lib_name,$(1)).a
LINK_LIBS := $(foreach d,firmware_host/common boards learner hal rt,$(if $(call lib_srcs,$(d)),$(call lib_file,$(d))))

define LIB_RULE
$(call lib_file,$(1)): $(patsubst %.cpp,$(BUILD)/obj/%.o,$(call lib_srcs,$(1)))
	@mkdir -p $$(@D)
	$(Q)rm -f $$@ && $(AR) rcs $$@ $$^
endef
$(foreach d,$(LIBDIRS),$(if $(call lib_srcs,$(d)),$(eval $(call LIB_RULE,$(d)))))

# The malloc interposer counts allocations per thread; ASan/TSan bring their own allocator.
ifeq ($(SAN),)
  INTERPOSER_OBJ := $(BUILD)/obj/rt/alloc_interposer.o
else
  INTERPOSER_OBJ :=
endif
ifeq ($(wildcard $(INTERPOSER_SRC)),)
  INTERPOSER_OBJ :=
endif

# Programs: one folder under firmware_host/ each (common/ is the shared library).
PROGRAMS := $(filter-out common,$(notdir $(patsubst %/,%,$(dir $(wildcard firmware_host/*/main.cpp)))))
BINS := $(patsubst %,$(BUILD)/bin/%,$(PROGRAMS))
define PROG_RULE
$(BUILD)/bin/$(1): $(patsubst %.cpp,$(BUILD)/obj/%.o,$(wildcard firmware_host/$(1)/*.cpp)) $(INTERPOSER_OBJ) $(LINK_LIBS)
	@mkdir -p $$(@D)
	@echo "  LINK    $$@"
	$(Q)$(CXX) $(LDFLAGS) -o $$@ $$(filter %.o,$$^) $(LINK_LIBS) $(LINK_LIBS) $(PROG_LIBS)
endef
$(foreach p,$(PROGRAMS),$(eval $(call PROG_RULE,$(p))))

# Test suites: one binary per folder under tests/ (tests/<folder>/*.cpp + tests/main.cpp).
# A suite links only the libraries its folder may use (the dependency direction of README.md).
SUITES := $(notdir $(patsubst %/,%,$(sort $(dir $(wildcard tests/*/*.cpp)))))
SUITE_BINS := $(patsubst %,$(BUILD)/tests/test_%,$(SUITES))
SUITE_DEPS_rt      := rt
SUITE_DEPS_hal     := hal rt
SUITE_DEPS_learner := learner rt
SUITE_DEPS_boards  := boards hal rt
SUITE_DEPS_toolchain := rt
suite_libs = $(if $(SUITE_DEPS_$(1)),$(foreach d,$(SUITE_DEPS_$(1)),$(if $(call lib_srcs,$(d)),$(call lib_file,$(d)))),$(LINK_LIBS))
define SUITE_RULE
$(BUILD)/tests/test_$(1): $(patsubst %.cpp,$(BUILD)/obj/%.o,$(wildcard tests/$(1)/*.cpp) tests/main.cpp) $(INTERPOSER_OBJ) $(call suite_libs,$(1))
	@mkdir -p $$(@D)
	@echo "  LINK    $$@"
	$(Q)$(CXX) $(LDFLAGS) -o $$@ $$(filter %.o,$$^) $(call suite_libs,$(1)) $(call suite_libs,$(1)) $(CPPUTEST_LIBS) $(PROG_LIBS)
endef
$(foreach s,$(SUITES),$(eval $(call SUITE_RULE,$(s))))

# The suites of toolchain/ scripts run them from the source tree, wherever the build folder is.
$(BUILD)/obj/tests/%.o: tests/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX     $<"
	$(Q)$(CXX) $(CPPFLAGS) -DRTDYNA_SOURCE_ROOT='"$(CURDIR)"' $(CPPUTEST_CFLAGS) $(CXXFLAGS) -c -o $@ $<

$(BUILD)/obj/%.o: %.cpp
	@mkdir -p $(@D)
	@echo "  CXX     $<"
	$(Q)$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c -o $@ $<

.DEFAULT_GOAL := all
.PHONY: all deps test test-build test-run run bench clean install programs suites
all: $(BINS)
programs: $(BINS)
suites: $(SUITE_BINS)

deps:
	@toolchain/deps.sh

# test: deps first (a fresh machine has no headers yet), then a parallel build, then every suite.
# TEST_STEPS prepare the suites (arm64: the emulator wrappers); TEST_AFTER run once the suites
# have run (the vcan VM) and write result files, named in TEST_EXTRA, that the summary counts.
TEST_EXTRA ?=
test: deps
	$(Q)$(MAKE) --no-print-directory -j$(NPROC) all suites
	$(Q)$(foreach s,$(TEST_STEPS),$(MAKE) --no-print-directory $(s) &&) true
	$(Q)RUN_AFTER_SUITES="$(foreach s,$(TEST_AFTER),$(MAKE) --no-print-directory $(s);)" \
	  toolchain/run_tests.sh $(BUILD) $(SUITE_BINS) -- $(TEST_EXTRA)

# One suite: make test-rt, make test-learner, ... (no deps check, no summary of others)
test-%: $(BUILD)/tests/test_%
	$(Q)toolchain/run_tests.sh $(BUILD) $< --

run: deps
	$(Q)$(MAKE) --no-print-directory -j$(NPROC) all
	$(Q)toolchain/run.sh $(BUILD) $(RUN_ARGS)

clean:
	rm -rf $(BUILD_ROOT)

install: all
	install -d $(DESTDIR)$(PREFIX)/bin
	install -m 755 $(BINS) $(DESTDIR)$(PREFIX)/bin/

# Benchmarks, fuzzing, the VM and the cross build live in toolchain/*.mk; each adds itself to BENCHES.
BENCHES :=
include $(sort $(wildcard toolchain/*.mk))
bench: deps
	$(Q)$(MAKE) --no-print-directory -j$(NPROC) all
	$(Q)for b in $(BENCHES); do $(MAKE) --no-print-directory $$b || exit 1; done

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
