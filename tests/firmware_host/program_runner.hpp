#pragma once
// Runs one of our programs (build/bin/NAME) from a suite, for the tests of the programs
// themselves. The suites live in <BUILD>/tests/, the programs in <BUILD>/bin/.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

namespace rtdyna::testing {

// <BUILD>/tests/test_firmware_host -> <BUILD>/bin/NAME
inline std::string program_path(const std::string& name) {
    char buf[4096];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) return "";
    std::string exe(buf, static_cast<std::size_t>(n));
    const std::string dir = exe.substr(0, exe.rfind('/'));
    return dir.substr(0, dir.rfind('/')) + "/bin/" + name;
}
inline bool have_program(const std::string& name) { return access(program_path(name).c_str(), X_OK) == 0; }

// The command that starts the program. Under an emulator (make ARCH=arm64 test: the suite runs
// in qemu-user and the host cannot exec an arm64 program by itself) the suite's wrapper names the
// emulator in RTDYNA_TEST_EMULATOR, and the program runs under it too.
inline std::string program_command(const std::string& name) {
    const char* emu = std::getenv("RTDYNA_TEST_EMULATOR");
    return (emu && *emu ? std::string(emu) + " " : std::string()) + program_path(name);
}

struct ProgramRun {
    int status = -1;  // the exit code, or -1 if it did not exit
    std::string out;  // stdout and stderr together
};
// A shell command line, its stdout and stderr together.
inline ProgramRun run_command(const std::string& command) {
    ProgramRun r;
    FILE* p = popen((command + " 2>&1").c_str(), "r");
    if (!p) return r;
    char line[512];
    while (fgets(line, sizeof line, p)) r.out += line;
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}
// A file's whole text ("" if it cannot be read): what a program wrote, or left as it was.
inline std::string file_text(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

inline ProgramRun run_program(const std::string& name, const std::string& args) {
    return run_command(program_command(name) + " " + args);
}

}  // namespace rtdyna::testing
