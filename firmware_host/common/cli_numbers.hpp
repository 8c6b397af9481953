#pragma once
// Numbers on every program's command line (CLI11): refuse_malformed_numbers(app) makes each
// floating-point option refuse nan and inf, and each unsigned one refuse a negative or too large
// value, with a ParseError naming the option; at_least(min) and above(min) are lower bounds with
// a readable message. Setup code only.
//
// Why one pass over the options and not a check per option: CLI11 2.1 reads "nan" as a double,
// and a NaN passes every range check (each comparison is false), so a `--duration-s nan` ran for
// ever; it also reads "-1" and 2^64 into a uint64_t as its maximum. No option of ours means
// anything by nan or inf, so every one refuses them, including options added later.
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace rtdyna::fw {

namespace cli_numbers_detail {

// The whole of s as a number, or false (then CLI11's own conversion names the error).
inline bool whole_double(const std::string& s, double& v) {
    const char* b = s.c_str();
    char* e = nullptr;
    v = std::strtod(b, &e);
    return e != b && *e == '\0';
}

inline std::string finite(std::string& s) {
    double v = 0;
    if (whole_double(s, v) && !std::isfinite(v)) return "not a finite number: " + s;
    return {};
}

inline std::string unsigned_in_range(std::string& s) {
    const std::size_t i = s.find_first_not_of(" \t");
    if (i != std::string::npos && s[i] == '-') return "must not be negative: " + s;
    const char* b = s.c_str();
    char* e = nullptr;
    errno = 0;
    (void)std::strtoull(b, &e, 0);
    if (e != b && *e == '\0' && errno == ERANGE) return "too large: " + s;
    return {};
}

}  // namespace cli_numbers_detail

// Checks for an option with only a lower bound: at_least(0) is ">= 0", above(0) "> 0", shown in
// --help and in the error ("must be >= 1 (got 0)"). CLI11's NonNegativeNumber and PositiveNumber
// are ranges up to DBL_MAX, and their message printed it in 310 digits.
inline CLI::Validator lower_bound(double min, bool strict) {
    char rule[40];
    std::snprintf(rule, sizeof rule, "%s %g", strict ? ">" : ">=", min);
    const std::string r = rule;
    return CLI::Validator(
        [min, strict, r](std::string& s) -> std::string {
            double v = 0;
            if (!cli_numbers_detail::whole_double(s, v)) return {};  // CLI11's conversion names it
            return (strict ? v > min : v >= min) ? "" : "must be " + r + " (got " + s + ")";
        },
        r);
}
inline CLI::Validator at_least(double min) { return lower_bound(min, false); }
inline CLI::Validator above(double min) { return lower_bound(min, true); }

// After every option of `app` and its subcommands is added, before app.parse(). Type names are
// CLI11's: FLOAT for float and double (also inside [FLOAT,FLOAT] and FLOAT ...), UINT for the
// unsigned integers. The checks have no description, so --help is unchanged.
inline void refuse_malformed_numbers(CLI::App& app) {
    for (CLI::Option* o : app.get_options()) {
        const std::string type = o->get_type_name();
        if (type.find("FLOAT") != std::string::npos) o->check(CLI::Validator(cli_numbers_detail::finite, ""));
        if (type.find("UINT") != std::string::npos) o->check(CLI::Validator(cli_numbers_detail::unsigned_in_range, ""));
    }
    for (CLI::App* sub : app.get_subcommands({})) refuse_malformed_numbers(*sub);
}

}  // namespace rtdyna::fw
