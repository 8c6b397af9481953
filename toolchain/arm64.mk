# The arm64 cross build (rig PCs are often Raspberry Pi or Jetson boards).
#
#   make ARCH=arm64          cross-builds every program into $(BUILD_ROOT)/arm64/bin/ with Debian's
#                            g++-aarch64-linux-gnu (installed on first use by toolchain/arm64-deps.sh)
#   make test ARCH=arm64     builds the unit suites for arm64 and runs them under qemu-aarch64-static
#
# The top Makefile already switches CXX/AR/-march/BUILD on ARCH=arm64; this file only brings the
# packages in before the first compile and runs the suites through the emulator.
# Measured times are in docs/vcan-vm.md.
ifeq ($(ARCH),arm64)

ARM64_QEMU := qemu-aarch64-static -L /usr/aarch64-linux-gnu

.PHONY: arm64-deps arm64-wrappers
arm64-deps:
	$(Q)toolchain/arm64-deps.sh

# Every object waits for the cross toolchain (order-only: no rebuild when the packages change).
ARM64_OBJS := $(patsubst %.cpp,$(BUILD)/obj/%.o,$(shell find rt hal learner boards firmware_host tests -name '*.cpp' 2>/dev/null))
$(ARM64_OBJS): | arm64-deps

# run_tests.sh executes each suite directly; an arm64 binary needs the emulator in front (this
# machine has no binfmt_misc registration, and we do not change the host's). One small script
# per suite, named like the suite so the summary reads the same. Suites that start our programs
# (vplant) put RTDYNA_TEST_EMULATOR in front of them.
$(BUILD)/qemu/test_%: $(BUILD)/tests/test_%
	@mkdir -p $(@D)
	$(Q)printf '#!/bin/sh\nRTDYNA_TEST_EMULATOR="$(ARM64_QEMU)" exec $(ARM64_QEMU) "%s" "$$@"\n' "$(abspath $<)" >$@ && chmod +x $@
SUITE_BINS := $(patsubst $(BUILD)/tests/%,$(BUILD)/qemu/%,$(SUITE_BINS))
arm64-wrappers: $(SUITE_BINS)
TEST_STEPS += arm64-wrappers

endif
