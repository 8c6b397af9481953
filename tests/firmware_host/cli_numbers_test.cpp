// refuse_malformed_numbers: text that is not a number on numeric options, nan and inf on
// floating-point ones, negative and too large values on unsigned ones, named errors in every
// program (a `--duration-s nan` once ran for ever, and `0.2abc` was "not in range").
#include "firmware_host/common/cli_numbers.hpp"
#include "tests/firmware_host/program_runner.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <CppUTest/TestHarness.h>

namespace {

struct Parsed {
    bool ok = false;
    std::string error;
    double d = 0;
    std::uint64_t u = 0;
    int i = 0;
    std::string text;
};

// One App with an option of each kind and a subcommand, guarded, parsing `args`.
Parsed parse(std::vector<std::string> args) {
    CLI::App app;
    Parsed p;
    std::vector<double> many;
    std::array<double, 2> pair{};
    double sub_x = 0, free = 0;
    app.add_option("--d", p.d)->check(CLI::Range(0.0, 10.0));
    app.add_option("--free", free);
    app.add_option("--many", many);
    app.add_option("--pair", pair);
    app.add_option("--u", p.u);
    app.add_option("--i", p.i)->check(CLI::Range(1, 63));
    app.add_option("--text", p.text);
    app.add_subcommand("sub")->add_option("--x", sub_x);
    rtdyna::fw::refuse_malformed_numbers(app);
    std::vector<const char*> argv{"prog"};
    for (const std::string& a : args) argv.push_back(a.c_str());
    try {
        app.parse(static_cast<int>(argv.size()), argv.data());
        p.ok = true;
    } catch (const CLI::ParseError& e) {
        p.error = e.what();
    }
    return p;
}

bool refused(const Parsed& p, const std::string& option) {
    return !p.ok && p.error.find(option) != std::string::npos;
}

}  // namespace

TEST_GROUP(CliNumbers){};

TEST(CliNumbers, nan_and_inf_on_a_floating_point_option_are_named_errors_even_inside_its_range_check) {
    for (const char* v : {"nan", "-NaN", "inf", "-Infinity", "1e400"}) {
        Parsed p = parse({"--free", v});
        CHECK_TEXT(refused(p, "--free: not a finite number"), (std::string(v) + ": " + p.error).c_str());
        p = parse({"--d", v});  // refused by the range (inf) or by the guard (nan), named either way
        CHECK_TEXT(refused(p, "--d"), (std::string(v) + ": " + p.error).c_str());
    }
    CHECK(refused(parse({"--d", "nan"}), "--d: not a finite number"));
    CHECK(refused(parse({"--many", "1", "nan"}), "--many: not a finite number"));
    CHECK(refused(parse({"--pair", "0", "inf"}), "--pair: not a finite number"));
    CHECK(refused(parse({"sub", "--x", "nan"}), "--x: not a finite number"));
}

TEST(CliNumbers, finite_numbers_and_text_options_are_left_to_the_options_own_checks) {
    Parsed p = parse({"--d", "2.5"});
    CHECK(p.ok);
    DOUBLES_EQUAL(2.5, p.d, 0);
    CHECK(refused(parse({"--d", "11"}), "--d"));  // its Range still applies
    p = parse({"--i", "0x10"});  // an integer in any base CLI11 reads
    CHECK(p.ok);
    LONGS_EQUAL(16, p.i);
    p = parse({"--text", "nan"});
    CHECK(p.ok);
    STRCMP_EQUAL("nan", p.text.c_str());
    CHECK(parse({"sub", "--x", "1e300"}).ok);
}

TEST(CliNumbers, text_that_is_not_a_number_is_named_so_before_the_range_check_can_call_it_out_of_range) {
    CHECK(refused(parse({"--d", "0.2abc"}), "--d: not a number: '0.2abc'"));
    CHECK(refused(parse({"--d", ""}), "--d: not a number: ''"));
    CHECK(refused(parse({"--i", "x"}), "--i: not an integer: 'x'"));
    CHECK(refused(parse({"--i", "2.5"}), "--i: not an integer: '2.5'"));
    CHECK(refused(parse({"--u", "12abc"}), "--u: not an integer"));
    CHECK(refused(parse({"--many", "1", "two"}), "--many: not a number: 'two'"));
    CHECK(refused(parse({"sub", "--x", "1..5"}), "--x: not a number"));
    CHECK(refused(parse({"--i", "64"}), "--i"));  // in range is still the range's
}

TEST(CliNumbers, a_negative_or_too_large_unsigned_value_is_a_named_error_not_its_maximum) {
    CHECK(refused(parse({"--u", "-1"}), "--u: must not be negative"));
    CHECK(refused(parse({"--u", " -3"}), "--u: must not be negative"));
    CHECK(refused(parse({"--u", "18446744073709551616"}), "--u: too large"));
    const Parsed p = parse({"--u", "18446744073709551615"});
    CHECK(p.ok);
    CHECK(p.u == UINT64_MAX);
}

TEST(CliNumbers, every_program_refuses_a_nan_duration_at_once_with_exit_2) {
    using rtdyna::testing::have_program;
    struct Case {
        const char* program;
        const char* args;
        const char* option;
    };
    const Case cases[] = {
        {"rtdyna", "--duration-s nan --table-bits 12", "--duration-s"},
        {"rtjitter", "--period-us 1000 -q --duration-s nan", "--duration-s"},
        {"vplant", "--board pendulum --bus loopback --duration nan", "--duration"},
        {"learn", "run --task pendulum --runs 1 --max-time nan", "--max-time"},
        {"learn", "run --task pendulum --runs 1 --max-time 1 --seed -1", "--seed"},
    };
    for (const Case& c : cases) {
        if (!have_program(c.program)) continue;
        // Under a time-out: before the check, each of these ran until killed.
        const auto r = rtdyna::testing::run_command("timeout 20 " + rtdyna::testing::program_command(c.program) + " " + c.args);
        CHECK_EQUAL_TEXT(2, r.status, (std::string(c.program) + " " + c.args + ": " + r.out).c_str());
        CHECK_TEXT(r.out.find(c.option) != std::string::npos, r.out.c_str());
    }
}

namespace {
// The error of `--x value` under `check` ("" when it parses).
std::string bound_error(const CLI::Validator& check, const char* value) {
    CLI::App app;
    double x = 0;
    app.add_option("--x", x)->check(check);
    rtdyna::fw::refuse_malformed_numbers(app);
    const char* argv[] = {"prog", "--x", value};
    try {
        app.parse(3, argv);
    } catch (const CLI::ParseError& e) {
        return e.what();
    }
    return {};
}
}  // namespace

TEST(CliNumbers, one_check_gives_both_bounds_in_one_rule_and_names_the_value) {
    const CLI::Validator both = rtdyna::fw::above(0, 1e6);
    CHECK_EQUAL("", bound_error(both, "1e6"));
    CHECK_EQUAL("", bound_error(both, "0.001"));
    CHECK_EQUAL("--x: must be > 0 and <= 1e+06 (got 0)", bound_error(both, "0"));
    CHECK_EQUAL("--x: must be > 0 and <= 1e+06 (got 2e6)", bound_error(both, "2e6"));
    CHECK_EQUAL("--x: must be > 0 and <= 1e+06 (got -1)", bound_error(both, "-1"));
    CHECK_EQUAL("--x: must be >= 3 (got 2)", bound_error(rtdyna::fw::at_least(3), "2"));
    CHECK_EQUAL("", bound_error(rtdyna::fw::at_least(3), "1e300"));
}
