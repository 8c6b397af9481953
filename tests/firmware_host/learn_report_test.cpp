// `learn report DIR`'s bad inputs, on the program itself: each option is checked before a figure
// or file is made, a failure never leaves the markdown file half-replaced or a temporary file
// behind, and a damaged result file is named and never counted as a run. gnuplot is a stand-in
// on PATH (one that makes its output, one that fails), so the tests need no gnuplot.
#include "tests/firmware_host/program_runner.hpp"
#include "tests/firmware_host/result_files.hpp"

#include <filesystem>
#include <fstream>
#include <string>

#include <CppUTest/TestHarness.h>

namespace fs = std::filesystem;
using rtdyna::testing::ProgramRun;

namespace {

const char* const kDoc = "# Results\n\n<!-- table2:begin -->\nold table\n<!-- table2:end -->\n\nlater text\n";

void write_file(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

}  // namespace

TEST_GROUP(LearnReportCli) {
    std::string dir;
    void setup() override {
        dir = rtdyna::testing::make_tmp();
        for (int seed : {1, 2})
            rtdyna::testing::write_run(dir + "/res", "sarsa", "pendulum", seed, rtdyna::testing::pendulum_curve(100 * seed));
        write_file(dir + "/RESULTS.md", kDoc);
        // Stand-ins for gnuplot: `ok` makes the PNG its script names, `broken` opens it and fails.
        const std::string output = "out=$(sed -n \"s/^set output '\\(.*\\)'$/\\1/p\" \"$1\"); ";
        const std::pair<const char*, std::string> bodies[] = {
            {"ok", output + "echo png > \"$out\"\n"},
            {"broken", output + ": > \"$out\"; echo 'line 1: boom' >&2; exit 1\n"}};
        for (const auto& [name, body] : bodies) {
            fs::create_directories(dir + "/" + name);
            write_file(dir + "/" + name + "/gnuplot", "#!/bin/sh\n" + body);
            fs::permissions(dir + "/" + name + "/gnuplot", fs::perms::owner_all);
        }
    }
    void teardown() override {
        std::error_code ec;
        if (!dir.empty()) fs::remove_all(dir, ec);
    }
    // `learn report ARGS` in dir, with the gnuplot stand-in `gnuplot`.
    ProgramRun report(const std::string& args, const std::string& gnuplot = "ok") {
        // A group, so that ARGS may send stdout elsewhere and keep stderr (run_command adds 2>&1).
        return rtdyna::testing::run_command("{ cd '" + dir + "' && PATH='" + dir + "/" + gnuplot + "':$PATH " +
                                            rtdyna::testing::program_command("learn") + " report " + args + "; }");
    }
    // Refused with exit 2 naming `names`, before anything was made.
    void check_refused(const std::string& args, const std::string& names) {
        const ProgramRun r = report(args);
        const std::string what = args + ": " + r.out;
        LONGS_EQUAL_TEXT(2, r.status, what.c_str());
        CHECK_TEXT(r.out.find(names) != std::string::npos, what.c_str());
        CHECK_EQUAL_TEXT(std::string(kDoc), rtdyna::testing::file_text(dir + "/RESULTS.md"), what.c_str());
        CHECK_TEXT(!fs::exists(dir + "/figs") && !fs::exists(dir + "/res/report"), what.c_str());
    }
};

TEST(LearnReportCli, a_bad_md_is_a_named_error_before_any_figure_and_leaves_no_temporary_file) {
    fs::create_directories(dir + "/sub");
    check_refused("res --md sub --figures figs", "--md: 'sub' is a folder");
    CHECK_FALSE(fs::exists(dir + "/sub.tmp"));
    check_refused("res --md '' --figures figs", "--md: needs a file name");
    CHECK_FALSE(fs::exists(dir + "/.tmp"));
    check_refused("res --md nowhere/R.md --figures figs", "--md: 'nowhere/R.md': its folder 'nowhere'");
    write_file(dir + "/lone.md", "intro\n<!-- table2:begin -->\nold\nthe rest of the file\n");
    check_refused("res --md lone.md --figures figs", "--md 'lone.md': needs no markers or one");
    CHECK_EQUAL("intro\n<!-- table2:begin -->\nold\nthe rest of the file\n", rtdyna::testing::file_text(dir + "/lone.md"));
}

TEST(LearnReportCli, an_unusable_figures_folder_is_refused_up_front_and_the_markdown_is_untouched) {
    check_refused("res --md RESULTS.md --figures RESULTS.md/x", "cannot make --figures 'RESULTS.md/x'");
    check_refused("res --no-md --figures RESULTS.md/x", "cannot make --figures 'RESULTS.md/x'");
    check_refused("res --md RESULTS.md --figures ''", "--figures is empty");
}

TEST(LearnReportCli, bad_cores_elapsed_and_notes_file_are_named_errors_that_change_nothing) {
    fs::create_directories(dir + "/sub");
    check_refused("res --md RESULTS.md --figures figs --cores -1", "--cores must be >= 1 (got -1)");
    check_refused("res --md RESULTS.md --figures figs --cores 0", "--cores must be >= 1 (got 0)");
    check_refused("res --md RESULTS.md --figures figs --elapsed -5", "--elapsed must be >= 0 seconds (got -5)");
    check_refused("res --md RESULTS.md --figures figs --notes-file sub", "--notes-file 'sub' is not a readable file");
    check_refused("res --md RESULTS.md --figures figs --notes-file ''", "--notes-file '' is not a readable file");
    check_refused("res --md RESULTS.md --figures figs --notes-file absent.md", "--notes-file 'absent.md'");
}

TEST(LearnReportCli, a_failing_gnuplot_exits_1_naming_the_figure_and_keeps_the_markdown_and_the_old_figure) {
    fs::create_directories(dir + "/figs");
    write_file(dir + "/figs/table2-fig7-pendulum.png", "the old figure");
    ProgramRun r = report("res --md RESULTS.md --figures figs", "broken");
    LONGS_EQUAL_TEXT(1, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("Figure 7 pendulum: gnuplot failed on res/report/fig7-pendulum.gp") != std::string::npos,
               r.out.c_str());
    CHECK_TEXT(r.out.find("'RESULTS.md' left as it was") != std::string::npos, r.out.c_str());
    CHECK_TEXT(r.out.find("table2-fig7-pendulum.png") == std::string::npos, r.out.c_str());  // not shown as made
    CHECK_EQUAL(std::string(kDoc), rtdyna::testing::file_text(dir + "/RESULTS.md"));
    CHECK_EQUAL("the old figure", rtdyna::testing::file_text(dir + "/figs/table2-fig7-pendulum.png"));
    CHECK_FALSE(fs::exists(dir + "/figs/table2-fig7-pendulum.png.part"));
    CHECK_FALSE(fs::exists(dir + "/RESULTS.md.tmp"));
    // With a working gnuplot the same report replaces the section and the figure.
    r = report("res --md RESULTS.md --figures figs");
    LONGS_EQUAL_TEXT(0, r.status, r.out.c_str());
    const std::string md = rtdyna::testing::file_text(dir + "/RESULTS.md");
    CHECK_TEXT(md.find("Runs merged: 2;") != std::string::npos, md.c_str());
    CHECK(md.find("(figs/table2-fig7-pendulum.png)") != std::string::npos);
    CHECK(md.find("old table") == std::string::npos);
    CHECK(md.find("\nlater text\n") != std::string::npos);
    CHECK_EQUAL("png\n", rtdyna::testing::file_text(dir + "/figs/table2-fig7-pendulum.png"));
}

TEST(LearnReportCli, a_damaged_result_is_named_and_not_counted_and_the_others_are_still_reported) {
    // A copy of a sweep's folder cut short: one JSON garbage, one curve cut mid-line.
    rtdyna::testing::write_run(dir + "/res", "sarsa", "pendulum", 3, rtdyna::testing::pendulum_curve(300));
    rtdyna::testing::write_run(dir + "/res", "sarsa", "pendulum", 4, rtdyna::testing::pendulum_curve(400));
    write_file(dir + "/res/sarsa/pendulum/seed-3.json", "\x1f\x8b garbage");
    write_file(dir + "/res/sarsa/pendulum/seed-4.csv", "task,algo,run,sim_time_s,test_return\npendulum,sarsa,1,100,-9");
    const ProgramRun r = report("res --no-md --figures figs");
    LONGS_EQUAL_TEXT(0, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("Runs merged: 2;") != std::string::npos, r.out.c_str());
    CHECK_TEXT(r.out.find("Not merged, unreadable (not counted as runs): `sarsa/pendulum/seed-3.json`, "
                          "`sarsa/pendulum/seed-4.csv`.") != std::string::npos,
               r.out.c_str());
    CHECK_TEXT(r.out.find("damaged result res/sarsa/pendulum/seed-3.json: not the JSON") != std::string::npos,
               r.out.c_str());
    CHECK_TEXT(r.out.find("damaged result res/sarsa/pendulum/seed-4.csv: truncated") != std::string::npos,
               r.out.c_str());
    // Nothing readable at all: no finished run, exit 2.
    for (int seed : {1, 2}) write_file(dir + "/res/sarsa/pendulum/seed-" + std::to_string(seed) + ".json", "");
    const ProgramRun none = report("res --no-md --figures figs");
    LONGS_EQUAL_TEXT(2, none.status, none.out.c_str());
    CHECK_TEXT(none.out.find("no finished runs in 'res'") != std::string::npos, none.out.c_str());
}

TEST(LearnReportCli, a_report_that_cannot_be_written_out_exits_1) {
    const ProgramRun r = report("res --no-md --figures figs > /dev/full");
    LONGS_EQUAL_TEXT(1, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("learn report: cannot write the output") != std::string::npos, r.out.c_str());
}
