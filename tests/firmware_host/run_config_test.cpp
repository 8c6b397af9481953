// The run configuration: TOML layer (schema, types, ranges, unknown keys) and the flags layer.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "firmware_host/common/run_config.hpp"
#include "firmware_host/common/run_config_cli.hpp"
#include "firmware_host/common/task_registry.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::fw;

namespace {

std::string write_temp(const std::string& text) {
    char name[] = "/tmp/rtdyna_cfg_XXXXXX";
    const int fd = mkstemp(name);
    if (fd < 0) return "";
    const ssize_t n = write(fd, text.data(), text.size());
    (void)n;
    close(fd);
    return name;
}

CliResult parse(std::vector<std::string> args) {
    std::vector<const char*> argv{"rtdyna"};
    for (auto& a : args) argv.push_back(a.c_str());
    return parse_command_line(static_cast<int>(argv.size()), argv.data());
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// rtdyna --config FILE with FILE holding `text`: refused with exit 2, in one line naming FILE.
// `file` is FILE's name (gone again on return).
CliResult refused_file(const std::string& text, std::string& file) {
    file = write_temp(text);
    auto r = parse({"--config", file});
    unlink(file.c_str());
    LONGS_EQUAL(static_cast<int>(CliResult::Mode::Exit), static_cast<int>(r.mode));
    LONGS_EQUAL(2, r.exit_code);
    CHECK_TEXT(contains(r.output, file), r.output.c_str());
    CHECK(r.output.find('\n') == std::string::npos);
    return r;
}

}  // namespace

TEST_GROUP(RunConfig) {};

TEST(RunConfig, applies_every_table_of_a_valid_file) {
    Config cfg;
    CHECK_FALSE(apply_board_defaults(cfg, "pendulum").has_value());
    auto e = apply_toml(cfg, R"(
[run]
bus = "vcan0"
algo = "sarsa"
planners = 3
prio = 70
duration_s = 12.5
seed = 42
[limits]
command_max = [2.0]
velocity_max = [30]
[watchdog]
stale_cycles = 5
on_fault = "exit"
[reset]
timeout_s = 3
[learner]
alpha = 0.1
model_from_tests = "starts"
)", "run.toml");
    CHECK_FALSE(e.has_value());
    STRCMP_EQUAL("vcan0", cfg.run.bus.c_str());
    CHECK(cfg.run.algo == Algo::Sarsa);
    LONGS_EQUAL(3, cfg.run.planners);
    LONGS_EQUAL(70, cfg.run.prio);
    DOUBLES_EQUAL(12.5, cfg.run.duration_s, 0);
    CHECK(cfg.run.seed == 42);
    DOUBLES_EQUAL(2.0, cfg.limits.command_max[0], 0);
    DOUBLES_EQUAL(30.0, cfg.limits.velocity_max[0], 0);
    LONGS_EQUAL(5, cfg.watchdog.stale_cycles);
    CHECK(cfg.watchdog.on_fault == OnFault::Exit);
    DOUBLES_EQUAL(3.0, cfg.reset.timeout_s, 0);
    CHECK(cfg.learner.alpha.has_value());
    DOUBLES_EQUAL(0.1, *cfg.learner.alpha, 0);
    CHECK_FALSE(cfg.learner.gamma.has_value());
    CHECK(cfg.learner.model_from_tests == rtdyna::learner::TestTrialData::start_states);
}

TEST(RunConfig, names_an_unknown_key_and_its_file) {
    Config cfg;
    auto e = apply_toml(cfg, "[run]\nprioo = 80\n", "my_run.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::UnknownKey);
    CHECK(contains(e->message, "run.prioo"));
    CHECK(contains(e->message, "my_run.toml"));
}

TEST(RunConfig, names_an_unknown_table) {
    Config cfg;
    auto e = apply_toml(cfg, "[watchdogg]\nstale_cycles = 3\n", "a.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::UnknownKey);
    CHECK(contains(e->message, "watchdogg"));
}

TEST(RunConfig, rejects_a_wrong_type_naming_the_key) {
    Config cfg;
    auto e = apply_toml(cfg, "[run]\nprio = \"high\"\n", "a.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::WrongType);
    CHECK(contains(e->message, "run.prio"));
    CHECK(contains(e->message, "integer"));
}

TEST(RunConfig, rejects_an_out_of_range_value) {
    Config cfg;
    auto e = apply_toml(cfg, "[run]\nprio = 120\n", "a.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::OutOfRange);
    CHECK(contains(e->message, "run.prio"));
    e = apply_toml(cfg, "[learner]\ngamma = 1.5\n", "a.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::OutOfRange);
    e = apply_toml(cfg, "[limits]\nvelocity_max = [1, 2, 3, 4]\n", "a.toml");
    CHECK(e.has_value());
    CHECK(contains(e->message, "limits.velocity_max"));
}

TEST(RunConfig, rejects_a_value_outside_its_choices) {
    Config cfg;
    auto e = apply_toml(cfg, "[run]\nalgo = \"qlearning\"\n", "a.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::BadValue);
    CHECK(contains(e->message, "run.algo"));
    e = apply_toml(cfg, "[learner]\nmodel_from_tests = \"some\"\n", "a.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::BadValue);
    CHECK(contains(e->message, "learner.model_from_tests"));
    CHECK(contains(e->message, "none, starts, all"));
    CHECK(cfg.learner.model_from_tests == rtdyna::learner::TestTrialData::none);
}

TEST(RunConfig, reports_a_syntax_error_with_its_line) {
    Config cfg;
    auto e = apply_toml(cfg, "[run]\nprio = = 3\n", "broken.toml");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::Syntax);
    CHECK(contains(e->message, "broken.toml:2"));
}

TEST(RunConfig, an_array_table_header_without_a_key_is_a_syntax_error_not_an_abort) {
    // toml++ 3.3.0 asserted here and aborted rtdyna (found by run_config_toml_fuzz).
    std::string f;
    const auto r = refused_file("[run]\nboard = \"pendulum\"\n[[ = 1\n", f);
    CHECK_TEXT(contains(r.output, "Syntax"), r.output.c_str());
}

TEST(RunConfig, an_error_quoting_a_two_line_key_or_string_of_the_file_stays_one_line) {
    // TOML writes a newline inside a string or a quoted key as \n (found by run_config_toml_fuzz).
    Config cfg;
    auto e = apply_board_defaults(cfg, "ts/li\nk");
    CHECK(e.has_value());
    CHECK_TEXT(e->message.find('\n') == std::string::npos && contains(e->message, "ts/li\\nk"), e->message.c_str());
    for (const char* text : {"[run]\n\"a\\nb\" = 1\n", "[run]\nalgo = \"dy\\nna\"\n", "\"x\\ty\" = 1\n"}) {
        Config c;
        e = apply_toml(c, text, "two.toml");
        CHECK(e.has_value());
        CHECK_TEXT(e->message.find('\n') == std::string::npos && contains(e->message, "two.toml"), e->message.c_str());
    }
}

TEST(RunConfig, refuses_an_unknown_board) {
    Config cfg;
    auto e = apply_board_defaults(cfg, "toaster");
    CHECK(e.has_value());
    CHECK(e->kind == ConfigError::Kind::UnknownBoard);
}

TEST(RunConfig, gives_each_board_its_limits) {
    Config cfg;
    CHECK_FALSE(apply_board_defaults(cfg, "pendulum").has_value());
    DOUBLES_EQUAL(3.0, cfg.limits.command_max[0], 0);  // Section V-A1: +-3 V
    CHECK(std::isnan(cfg.limits.penalty));
    CHECK_FALSE(apply_board_defaults(cfg, "twolink").has_value());
    DOUBLES_EQUAL(1.25, cfg.limits.position_max[0], 0);  // Section V-B2 workspace
    DOUBLES_EQUAL(-100.0, cfg.limits.penalty, 0);
}

TEST(RunConfig, flags_override_the_file) {
    const std::string f = write_temp("[run]\nprio = 70\nduration_s = 5\nbus = \"vcan0\"\n");
    auto r = parse({"--config", f, "--prio", "90"});
    unlink(f.c_str());
    LONGS_EQUAL(static_cast<int>(CliResult::Mode::Run), static_cast<int>(r.mode));
    LONGS_EQUAL(90, r.cfg.run.prio);                   // flag
    DOUBLES_EQUAL(5.0, r.cfg.run.duration_s, 0);       // file
    STRCMP_EQUAL("vcan0", r.cfg.run.bus.c_str());      // file
}

TEST(RunConfig, later_files_override_earlier_ones_and_the_board_file_sets_limits) {
    const std::string a = write_temp("[run]\nboard = \"twolink\"\nprio = 70\n");
    const std::string b = write_temp("[run]\nprio = 60\n[limits]\nposition_max = [1.0, 1.25]\n");
    auto r = parse({"--config", a, "--config", b});
    unlink(a.c_str());
    unlink(b.c_str());
    LONGS_EQUAL(static_cast<int>(CliResult::Mode::Run), static_cast<int>(r.mode));
    STRCMP_EQUAL("twolink", r.cfg.run.board.c_str());
    LONGS_EQUAL(60, r.cfg.run.prio);
    DOUBLES_EQUAL(1.0, r.cfg.limits.position_max[0], 0);
    DOUBLES_EQUAL(-1.25, r.cfg.limits.position_min[1], 0);  // twolink default kept
}

TEST(RunConfig, a_bad_file_exits_2_naming_key_and_file) {
    std::string f;
    const auto r = refused_file("[run]\nplanerz = 2\n", f);
    CHECK(contains(r.output, "UnknownKey"));
    CHECK(contains(r.output, "run.planerz"));
}

TEST(RunConfig, a_bad_flag_exits_2_with_one_line) {
    auto r = parse({"--prio", "120"});
    LONGS_EQUAL(2, r.exit_code);
    CHECK(contains(r.output, "--prio"));
    CHECK(r.output.find('\n') == std::string::npos);
    r = parse({"--no-such-flag"});
    LONGS_EQUAL(2, r.exit_code);
    CHECK(contains(r.output, "no-such-flag"));
    r = parse({"--algo", "ppo"});
    LONGS_EQUAL(2, r.exit_code);
    CHECK(contains(r.output, "--algo"));
    r = parse({"--board", "toaster"});
    LONGS_EQUAL(2, r.exit_code);
    CHECK(contains(r.output, "toaster"));
}

TEST(RunConfig, help_exits_0_with_the_flags) {
    auto r = parse({"--help"});
    LONGS_EQUAL(0, r.exit_code);
    CHECK(contains(r.output, "--planners"));
    CHECK(contains(r.output, "report"));
}

TEST(RunConfig, the_report_subcommand_takes_a_folder) {
    auto r = parse({"report", "/tmp"});
    LONGS_EQUAL(static_cast<int>(CliResult::Mode::Report), static_cast<int>(r.mode));
    STRCMP_EQUAL("/tmp", r.report_dir.c_str());
}

TEST(RunConfig, a_tick_that_does_not_divide_the_step_is_refused) {
    auto r = parse({"--control-step-s", "0.03", "--tick-us", "7000"});
    LONGS_EQUAL(2, r.exit_code);
    CHECK(contains(r.output, "tick_us"));
    r = parse({"--control-step-s", "0.03", "--tick-us", "5000"});
    LONGS_EQUAL(static_cast<int>(CliResult::Mode::Run), static_cast<int>(r.mode));
}

TEST(RunConfig, the_example_files_load) {
    for (const char* f : {"firmware_host/rtdyna/configs/run.toml", "firmware_host/rtdyna/configs/pendulum.toml",
                          "firmware_host/rtdyna/configs/twolink.toml"}) {
        Config cfg;
        const auto e = load_config(cfg, {f}, std::nullopt);
        CHECK_TEXT(!e.has_value(), e ? e->message.c_str() : f);
    }
    Config cfg;
    CHECK_FALSE(load_config(cfg, {"firmware_host/rtdyna/configs/twolink.toml"}, std::nullopt).has_value());
    DOUBLES_EQUAL(-100.0, cfg.limits.penalty, 0);
}

TEST(RunConfig, a_tick_shorter_than_the_shortest_tick_is_refused_by_flag_and_by_file) {
    for (const char* t : {"1", "99"}) {
        const auto r = parse({"--tick-us", t});
        LONGS_EQUAL(2, r.exit_code);
        CHECK_TEXT(contains(r.output, "--tick-us") && contains(r.output, "100 us"), r.output.c_str());
    }
    std::string f;
    const auto r = refused_file("[run]\ntick_us = 1\n", f);
    CHECK_TEXT(contains(r.output, "run.tick_us"), r.output.c_str());
    CHECK(parse({"--tick-us", "100", "--control-step-s", "0.03"}).mode == CliResult::Mode::Run);
}

TEST(RunConfig, a_summary_json_that_cannot_be_written_is_refused_before_the_run_and_creates_nothing) {
    for (const char* p : {"/tmp", "/etc/passwd/x", "/no/such/folder/s.json"}) {
        const auto r = parse({"--summary-json", p});
        LONGS_EQUAL_TEXT(2, r.exit_code, p);
        CHECK_TEXT(contains(r.output, "--summary-json") && contains(r.output, p), r.output.c_str());
    }
    CHECK(access("/etc/passwd/x", F_OK) != 0);
    const auto r = parse({"--summary-json", ""});
    LONGS_EQUAL(2, r.exit_code);
    CHECK_TEXT(contains(r.output, "--summary-json"), r.output.c_str());
    std::string f;
    CHECK(contains(refused_file("[run]\nsummary_json = \"\"\n", f).output, "run.summary_json"));
    CHECK(parse({"--summary-json", "/tmp/rtdyna_summary_ok.json"}).mode == CliResult::Mode::Run);
    CHECK(access("/tmp/rtdyna_summary_ok.json", F_OK) != 0);  // checked, not created
}

TEST(RunConfig, limit_arrays_of_another_length_than_the_board_has_or_with_a_zero_limit_are_named_errors) {
    struct Case { const char* text; const char* key; };
    for (const Case& c : {Case{"[limits]\nvelocity_max = [0.0]\n", "limits.velocity_max[0]"},
                          Case{"[limits]\ncommand_max = [-1.0]\n", "limits.command_max[0]"},
                          Case{"[limits]\ncommand_max = []\n", "limits.command_max"},
                          Case{"[limits]\ncommand_max = [3.0, 3.0]\n", "limits.command_max"},
                          Case{"[limits]\nposition_min = [-1.0, -1.0]\n", "limits.position_min"},
                          Case{"[run]\nboard = \"twolink\"\n[limits]\nvelocity_max = [1.0]\n", "limits.velocity_max"},
                          Case{"[reset]\nsettle_velocity = 0\n", "reset.settle_velocity"},
                          Case{"[reset]\nkp = 0\n", "reset.kp"},
                          Case{"[learner]\nalpha = 0\n", "learner.alpha"}}) {
        std::string f;
        const auto r = refused_file(c.text, f);
        CHECK_TEXT(contains(r.output, c.key), r.output.c_str());
    }
}

TEST(RunConfig, every_board_has_as_many_limits_as_its_task_has_actuators_and_joints) {
    for (const char* b : {"pendulum", "twolink", "cartpole", "cartdoublepole"}) {
        Config cfg;
        CHECK_FALSE(apply_board_defaults(cfg, b).has_value());
        const TaskEntry* t = task_for_board(b);
        CHECK_TEXT(t != nullptr, b);
        LONGS_EQUAL_TEXT(t->problem.action_dim, cfg.limits.actuators, b);
        LONGS_EQUAL_TEXT(t->problem.state_dim / 2, cfg.limits.joints, b);
    }
}

TEST(RunConfig, planners_beyond_the_algorithms_limit_are_refused_and_the_help_gives_the_limits) {
    auto r = parse({"--planners", "64"});
    LONGS_EQUAL(2, r.exit_code);
    CHECK_TEXT(contains(r.output, "--planners") && contains(r.output, "[0, 63]"), r.output.c_str());
    r = parse({"--algo", "llfqi", "--planners", "0"});
    LONGS_EQUAL(2, r.exit_code);
    CHECK_TEXT(contains(r.output, "[1, 64]"), r.output.c_str());
    CHECK(parse({"--algo", "llfqi", "--planners", "64"}).mode == CliResult::Mode::Run);
    LONGS_EQUAL(2, parse({"--planners", "256"}).exit_code);
    std::string f;
    CHECK(contains(refused_file("[run]\nalgo = \"dyna\"\nplanners = 100\n", f).output, "run.planners"));
    r = parse({"--help"});
    CHECK_TEXT(contains(r.output, "dyna: 0 to 63, llfqi: 1 to 64"), r.output.c_str());
}

TEST(RunConfig, a_virtual_board_on_a_bus_without_a_pty_is_refused) {
    for (const char* bus : {"loopback", "vcan0"}) {
        const auto r = parse({"--bus", bus, "--virtual-board"});
        LONGS_EQUAL_TEXT(2, r.exit_code, bus);
        CHECK_TEXT(contains(r.output, "--virtual-board"), r.output.c_str());
    }
    CHECK(parse({"--bus", "serial:pty", "--board", "twolink", "--virtual-board"}).mode == CliResult::Mode::Run);
}
