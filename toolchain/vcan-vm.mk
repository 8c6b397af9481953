# The vcan scenarios: real SocketCAN in a small qemu VM (this machine's kernel has no CAN).
#
#   make vcan-test                  builds static binaries, boots the VM, runs every scenario
#   make vcan-test VCAN_SCENARIOS="probe hal"   only some of them
#   make vcan-test HOST=1           the same scenarios natively, on a host whose kernel has vcan
#   make vcan-native-vm             `make vcan-test HOST=1` itself, run in the VM on this machine's
#                                   own root file system (9p): the native mode on a kernel with vcan
#   make test                       runs vcan-test and vcan-native-vm after the unit suites and
#                                   counts their lines (not with ARCH=arm64 or SAN=...; VCAN=0
#                                   leaves both out, VCAN_NATIVE_VM=0 or HOST=1 the second)
#
# The kernel is fetched once into $(BUILD_ROOT)/vm/kernel (see toolchain/vcan-vm/fetch-kernel.sh).
# Static binaries are relinked from the normal build's objects (same flags, nothing recompiled).
# See docs/vcan-vm.md.

VCAN_DIR       := toolchain/vcan-vm
VM_DIR         := $(BUILD_ROOT)/vm
VM_STATIC      := $(BUILD)/vm-static
# HOST=1 has its own result file: the native mode's VM writes it into the build folder that holds
# the scenario VM's.
VCAN_RESULTS   := $(BUILD)/results/vcan$(if $(filter 1,$(HOST)),-host).txt
VCAN_NATIVE_VM_RESULTS := $(BUILD)/results/vcan-native-vm.txt
# In this order (cheap checks of the VM first); a scenario is toolchain/vcan-vm/scenarios/<name>.sh.
VCAN_ORDER     := probe hal plant candump faults two-boards
VCAN_SCENARIOS ?= $(filter $(notdir $(basename $(wildcard $(VCAN_DIR)/scenarios/*.sh))),$(VCAN_ORDER))
HOST           ?= 0
VCAN           ?= 1
VCAN_NATIVE_VM ?= 1

# What the scenarios carry into the VM: the probe, the programs and the hal suite (when they exist).
VCAN_PROGS  := $(filter vplant rtdyna,$(PROGRAMS))
VCAN_SUITES := $(filter hal,$(SUITES))
# The scenarios' own tools (toolchain/vcan-vm/*.cpp besides the probe) link the boards/hal/rt
# libraries; they are static in both modes (a static binary runs natively too).
VCAN_TOOLS  := $(VM_STATIC)/bin/vcan-decode $(VM_STATIC)/bin/vcan-two-boards
VCAN_TOOL_LIBS := $(foreach d,boards hal rt,$(if $(call lib_srcs,$(d)),$(call lib_file,$(d))))
VCAN_STATIC := $(VM_STATIC)/bin/vcan-probe $(VCAN_TOOLS) $(patsubst %,$(VM_STATIC)/bin/%,$(VCAN_PROGS)) \
               $(patsubst %,$(VM_STATIC)/bin/test_%,$(VCAN_SUITES))
VCAN_NATIVE := $(VM_STATIC)/bin/vcan-probe $(VCAN_TOOLS) $(patsubst %,$(BUILD)/bin/%,$(VCAN_PROGS)) \
               $(patsubst %,$(BUILD)/tests/test_%,$(VCAN_SUITES))

$(VM_STATIC)/bin/vcan-probe: $(VCAN_DIR)/probe.cpp
	@mkdir -p $(@D)
	@echo "  LINK    $@ (static)"
	$(Q)$(CXX) -std=$(CXXSTD) -O2 -Wall -Wextra -Werror -static -o $@ $<

# glibc's static getaddrinfo/getpwnam warnings are harmless here: nothing in the VM resolves names.
# rt/alloc_interposer.o defines malloc & co. and forwards to __libc_malloc, which lives in the same
# object of libc.a as glibc's own malloc: --allow-multiple-definition keeps the first definition
# (the interposer, linked before libc), which is what symbol interposition does in a dynamic link.
define VCAN_PROG_RULE
$(VM_STATIC)/bin/$(1): $(patsubst %.cpp,$(BUILD)/obj/%.o,$(wildcard firmware_host/$(1)/*.cpp)) $(INTERPOSER_OBJ) $(LINK_LIBS)
	@mkdir -p $$(@D)
	@echo "  LINK    $$@ (static)"
	$(Q)rm -f $$@; $(CXX) $(LDFLAGS) -static -Wl,--allow-multiple-definition -o $$@ $$(filter %.o,$$^) $(LINK_LIBS) $(LINK_LIBS) $(PROG_LIBS) 2>&1 | grep -v -e 'statically linked applications requires at runtime' -e 'in function' >&2 || true
	$(Q)test -x $$@
endef
define VCAN_SUITE_RULE
$(VM_STATIC)/bin/test_$(1): $(patsubst %.cpp,$(BUILD)/obj/%.o,$(wildcard tests/$(1)/*.cpp) tests/main.cpp) $(INTERPOSER_OBJ) $(call suite_libs,$(1))
	@mkdir -p $$(@D)
	@echo "  LINK    $$@ (static)"
	$(Q)rm -f $$@; $(CXX) $(LDFLAGS) -static -Wl,--allow-multiple-definition -o $$@ $$(filter %.o,$$^) $(call suite_libs,$(1)) $(call suite_libs,$(1)) $(CPPUTEST_LIBS) $(PROG_LIBS) 2>&1 | grep -v -e 'statically linked applications requires at runtime' -e 'in function' >&2 || true
	$(Q)test -x $$@
endef
$(VM_STATIC)/bin/vcan-decode: $(BUILD)/obj/$(VCAN_DIR)/decode.o $(VCAN_TOOL_LIBS)
	@mkdir -p $(@D)
	@echo "  LINK    $@ (static)"
	$(Q)$(CXX) $(LDFLAGS) -static -o $@ $< $(VCAN_TOOL_LIBS) $(VCAN_TOOL_LIBS)
$(VM_STATIC)/bin/vcan-two-boards: $(BUILD)/obj/$(VCAN_DIR)/two_boards.o $(VCAN_TOOL_LIBS)
	@mkdir -p $(@D)
	@echo "  LINK    $@ (static)"
	$(Q)rm -f $@; $(CXX) $(LDFLAGS) -static -o $@ $< $(VCAN_TOOL_LIBS) $(VCAN_TOOL_LIBS) 2>&1 | grep -v -e 'statically linked applications requires at runtime' -e 'in function' >&2 || true
	$(Q)test -x $@
$(foreach p,$(VCAN_PROGS),$(eval $(call VCAN_PROG_RULE,$(p))))
$(foreach s,$(VCAN_SUITES),$(eval $(call VCAN_SUITE_RULE,$(s))))

.PHONY: vcan-test vcan-bins vcan-results vcan-native-vm vcan-native-vm-results
ifeq ($(HOST),1)
vcan-bins: $(VCAN_NATIVE)
VCAN_RUN_FLAGS := --host $(patsubst %,--bin %,$(VCAN_NATIVE))
else
vcan-bins: $(VCAN_STATIC)
VCAN_RUN_FLAGS := $(patsubst %,--bin %,$(VCAN_STATIC))
endif

# vcan-results never fails the make: a failed build or scenario becomes a failed line in the
# results file, so that `make test` still prints its one summary line.
vcan-results:
	$(Q)rm -f $(VCAN_RESULTS); mkdir -p $(dir $(VCAN_RESULTS))
	$(Q)if $(MAKE) --no-print-directory -j$(NPROC) vcan-bins; then \
	  $(VCAN_DIR)/run.sh --out $(VCAN_RESULTS) --vm-dir $(VM_DIR) $(VCAN_RUN_FLAGS) $(VCAN_SCENARIOS) || true; \
	else echo "vcan-build: 0 passed, 1 failed (static binaries did not build)" >$(VCAN_RESULTS); fi

vcan-test:
	$(Q)$(MAKE) --no-print-directory vcan-results
	$(Q)! grep -qE '[1-9][0-9]* failed' $(VCAN_RESULTS)

# The native mode in the VM: HOST=1's binaries are built here first, so that the VM's make (which
# would compile under TCG) finds them up to date. Like vcan-results, it never fails the make.
vcan-native-vm-results:
	$(Q)rm -f $(VCAN_NATIVE_VM_RESULTS); mkdir -p $(dir $(VCAN_NATIVE_VM_RESULTS))
	$(Q)if $(MAKE) --no-print-directory -j$(NPROC) HOST=1 vcan-bins; then \
	  $(VCAN_DIR)/run.sh --native-vm --out $(VCAN_NATIVE_VM_RESULTS) --vm-dir $(VM_DIR) --repo $(CURDIR) \
	    --build-root $(BUILD_ROOT) $(VCAN_SCENARIOS) || true; \
	else echo "vcan-native-vm-build: 0 passed, 1 failed (HOST=1's binaries did not build)" >$(VCAN_NATIVE_VM_RESULTS); fi

vcan-native-vm:
	$(Q)$(MAKE) --no-print-directory vcan-native-vm-results
	$(Q)! grep -qE '[1-9][0-9]* failed' $(VCAN_NATIVE_VM_RESULTS)

# make test: the VM runs after the unit suites (TEST_AFTER in the top Makefile), and
# run_tests.sh counts its lines after the suites' own.
ifeq ($(ARCH)$(SAN)$(VCAN),x86-64-v31)
TEST_AFTER  += vcan-results
TEST_EXTRA  += $(VCAN_RESULTS)
ifeq ($(VCAN_NATIVE_VM)$(HOST),10)   # with HOST=1 vcan-results already is the native mode
TEST_AFTER  += vcan-native-vm-results
TEST_EXTRA  += $(VCAN_NATIVE_VM_RESULTS)
endif
endif
