// The rtjitter program's bad inputs: output paths that cannot take the results, the same file
// for both outputs, a CPU below -1, a run shorter than its period and a load generator with
// nothing to run are named errors with exit 2, before anything is measured and without touching a
// file; a write that fails only at the end still exits non-zero.
#include "tests/firmware_host/program_runner.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include <CppUTest/TestHarness.h>

using rtdyna::testing::file_text;
using rtdyna::testing::have_program;
using rtdyna::testing::program_command;
using rtdyna::testing::run_command;

namespace {

bool exists(const std::string& path) { return access(path.c_str(), F_OK) == 0; }

// rtjitter ARGS under a time-out (a period longer than the run once slept it whole).
rtdyna::testing::ProgramRun rtjitter(const std::string& args) {
    return run_command("timeout 20 " + program_command("rtjitter") + " " + args);
}

// `rtjitter ARGS` is refused with exit 2, naming `error`, and measures nothing (prints no table).
void check_refused(const std::string& args, const std::string& error) {
    const auto r = rtjitter(args);
    const std::string what = "rtjitter " + args + ": " + r.out;
    CHECK_EQUAL_TEXT(2, r.status, what.c_str());
    CHECK_TEXT(r.out.find(error) != std::string::npos, what.c_str());
    CHECK_TEXT(r.out.find("cycles") == std::string::npos, what.c_str());
}

// A measurement that would take a second: long enough to tell a refusal from a run.
const std::string kRun = "-q --best-effort --period-us 1000 --duration-s 1 ";
// A short one that succeeds, also without real-time privileges.
const std::string kShortRun = "-q --best-effort --period-us 1000 --duration-s 0.05 ";

}  // namespace

TEST_GROUP(RtjitterCli) {
    std::string dir;
    void setup() override {
        if (!have_program("rtjitter")) UT_PRINT("skipped: rtjitter not built (make all)");
        char tmpl[] = "/tmp/rtjitter_cli_test.XXXXXX";
        const char* d = mkdtemp(tmpl);
        dir = d ? d : "";
    }
    void teardown() override {
        if (!dir.empty()) system(("rm -rf " + dir).c_str());
    }
    // An existing output file with known content, to see that a refused run leaves it alone.
    std::string kept_file() {
        const std::string f = dir + "/kept";
        std::ofstream(f) << "earlier figures\n";
        return f;
    }
};

TEST(RtjitterCli, an_output_path_that_cannot_be_written_is_refused_by_flag_and_path_before_measuring_and_touches_no_file) {
    if (!have_program("rtjitter")) return;
    const std::string kept = kept_file();
    const std::string fresh = dir + "/fresh";
    check_refused(kRun + "--json " + kept + "/x --histfile " + fresh, "--json: '" + kept + "/x': Not a directory");
    check_refused(kRun + "--histfile " + dir + " --json " + fresh, "--histfile: '" + dir + "' is a folder");
    check_refused(kRun + "--histfile " + dir + "/no/such --json " + kept, "--histfile: '" + dir + "/no/such': its folder '" + dir + "/no'");
    check_refused(kRun + "--json " + fresh + " --histfile " + kept + "/x", "--histfile: '" + kept + "/x'");
    STRCMP_EQUAL("earlier figures\n", file_text(kept).c_str());
    CHECK(!exists(fresh));
    // A failure that can only show while writing still fails the run.
    const auto full = rtjitter(kShortRun + "--json /dev/full");
    CHECK_EQUAL_TEXT(1, full.status, full.out.c_str());
    CHECK_TEXT(full.out.find("cannot write --json /dev/full") != std::string::npos, full.out.c_str());
}

TEST(RtjitterCli, the_same_file_for_both_outputs_is_refused_however_it_is_spelt) {
    if (!have_program("rtjitter")) return;
    const std::string kept = kept_file();
    check_refused(kRun + "--json " + dir + "/f --histfile " + dir + "/f", "are the same file");
    check_refused(kRun + "--json " + dir + "/f --histfile " + dir + "/./f", "are the same file");
    check_refused(kRun + "--json " + kept + " --histfile " + dir + "/../" + dir.substr(dir.rfind('/') + 1) + "/kept",
                  "are the same file");
    CHECK_EQUAL(0, symlink(kept.c_str(), (dir + "/link").c_str()));
    check_refused(kRun + "--json " + kept + " --histfile " + dir + "/link", "--histfile " + dir + "/link and --json " + kept);
    STRCMP_EQUAL("earlier figures\n", file_text(kept).c_str());
    CHECK(!exists(dir + "/f"));
    const auto two = rtjitter(kShortRun + "--json " + dir + "/j --histfile " + dir + "/h");
    CHECK_EQUAL_TEXT(0, two.status, two.out.c_str());
    CHECK(file_text(dir + "/j").find("\"cycles\": 50") != std::string::npos);
    CHECK(file_text(dir + "/h").find("# Total:") != std::string::npos);
}

TEST(RtjitterCli, an_empty_output_path_is_refused) {
    if (!have_program("rtjitter")) return;
    check_refused(kRun + "--json ''", "--json: needs a file name");
    check_refused(kRun + "--histfile ''", "--histfile: needs a file name");
}

TEST(RtjitterCli, a_cpu_below_minus_one_is_refused_and_minus_one_still_means_not_pinned) {
    if (!have_program("rtjitter")) return;
    check_refused(kRun + "--cpu -2", "--cpu -2: the requested CPU does not exist");
    check_refused(kRun + "--cpu -7", "--cpu -7");
    check_refused(kRun + "--cpu 4096", "--cpu 4096: the requested CPU does not exist");
    const auto unpinned = rtjitter(kShortRun + "--cpu -1 --json " + dir + "/j");
    CHECK_EQUAL_TEXT(0, unpinned.status, unpinned.out.c_str());
    CHECK(file_text(dir + "/j").find("\"cpu\": -1,") != std::string::npos);
}

TEST(RtjitterCli, a_duration_shorter_than_one_period_is_refused_at_once_and_one_period_is_enough) {
    if (!have_program("rtjitter")) return;
    check_refused("-q --best-effort --period-us 10000000 --duration-s 0.2",
                  "--duration-s 0.2 is shorter than one --period-us 10000000");
    check_refused("-q --best-effort --period-us 20000 --duration-s 0.01", "--duration-s 0.01");
    const auto one = rtjitter("-q --best-effort --period-us 10000 --duration-s 0.01 --json " + dir + "/j");
    CHECK_EQUAL_TEXT(0, one.status, one.out.c_str());
    CHECK(file_text(dir + "/j").find("\"cycles\": 1,") != std::string::npos);
}

TEST(RtjitterCli, a_load_generator_with_no_load_or_with_the_measurements_options_is_refused) {
    if (!have_program("rtjitter")) return;
    check_refused("--load-only --duration-s 1", "--load-only needs --load N");
    check_refused("--load-only --load 0 --duration-s 1", "--load-only needs --load N");
    check_refused("--load-only --load 1 --duration-s 1 --json " + dir + "/j", "--json excludes --load-only");
    check_refused("--load-only --load 1 --duration-s 1 --period-us 500", "--period-us excludes --load-only");
    CHECK(!exists(dir + "/j"));
    const auto load = rtjitter("--load-only --load 1 --cpu -1 --duration-s 0.05");
    CHECK_EQUAL_TEXT(0, load.status, load.out.c_str());
}
