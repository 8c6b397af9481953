// The one main() of every CppUTest suite binary.
// CppUTest returns the failure count, which wraps at 256 as an exit status: clamp it.
#include <CppUTest/CommandLineTestRunner.h>
#include <CppUTest/MemoryLeakWarningPlugin.h>

int main(int argc, char** argv) {
    // The suites run real threads (planners, model thread, logger, boards) that allocate while
    // the test thread does. CppUTest's default leak-detecting new/delete keep their list without
    // a lock: two threads at once once linked a node to itself, and a later delete searched that
    // list forever (seen as a hung test_firmware_host on a loaded machine). These take a mutex.
    MemoryLeakWarningPlugin::turnOnThreadSafeNewDeleteOverloads();
    const int failures = CommandLineTestRunner::RunAllTests(argc, argv);
    return failures > 0 ? 1 : 0;
}
