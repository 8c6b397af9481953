#pragma once
// Numbers on every program's command line (CLI11): refuse_malformed_numbers(app) makes each
// numeric option refuse text that is not a number, each floating-point one nan and inf, and each
// unsigned one a negative or too large value, with a ParseError naming the option; at_least(min)
// and above(min[, max]) are bounds with a readable message. Setup code only.
//
// Why one pass over the options and not a check per option: CLI11 2.1 reads "nan" as a double,
// and a NaN passes every range check (each comparison is false), so a `--duration-s nan` ran for
// ever; it also reads "-1" and 2^64 into a uint64_t as its maximum, and runs an option's range
// check before its conversion, so `0.2abc` was "not in range". No option of ours means anything
// by nan or inf, so every one refuses them, including options added later.
#include <CLI/CLI.hpp>

#include <cctype>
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

// The whole of s as an integer the way CLI11 reads one (any base strtoll knows), or false.
inline bool whole_integer(const std::string& s) {
    const char* b = s.c_str();
    char* e = nullptr;
    (void)std::strtoll(b, &e, 0);
    return e != b && *e == '\0';
}

enum class Kind { Float, Int, Uint };

// One check per value, run before the option's own (range) checks.
inline std::string number(Kind k, const std::string& s) {
    if (k == Kind::Float) {
        double v = 0;
        if (!whole_double(s, v)) return "not a number: '" + s + "'";
        if (!std::isfinite(v)) return "not a finite number: " + s;
        return {};
    }
    const std::size_t i = s.find_first_not_of(" \t");
    if (k == Kind::Uint && i != std::string::npos && s[i] == '-') return "must not be negative: " + s;
    if (!whole_integer(s)) return "not an integer: '" + s + "'";
    if (k == Kind::Uint) {
        errno = 0;
        (void)std::strtoull(s.c_str(), nullptr, 0);
        if (errno == ERANGE) return "too large: " + s;
    }
    return {};
}

// The kind of every value of an option, from CLI11's type name ("FLOAT", "[FLOAT,FLOAT]",
// "UINT ..."; what follows a ':' describes its checks); false if not all numbers of one kind.
inline bool kind_of(const std::string& type_name, Kind& k) {
    const std::string t = type_name.substr(0, type_name.find(':'));
    bool any = false;
    std::string word;
    for (std::size_t i = 0; i <= t.size(); ++i) {
        if (i < t.size() && std::isalpha(static_cast<unsigned char>(t[i]))) {
            word += t[i];
            continue;
        }
        if (word.empty()) continue;
        Kind w;
        if (word == "FLOAT") w = Kind::Float;
        else if (word == "INT") w = Kind::Int;
        else if (word == "UINT") w = Kind::Uint;
        else return false;
        if (any && w != k) return false;
        k = w;
        any = true;
        word.clear();
    }
    return any;
}

}  // namespace cli_numbers_detail

// Checks for an option with a lower bound and perhaps an upper one: at_least(0) is ">= 0",
// above(0) "> 0", above(0, 1e6) "> 0 and <= 1e+06", shown in --help and in the error ("must be
// >= 1 (got 0)"). CLI11's NonNegativeNumber and PositiveNumber are ranges up to DBL_MAX, and their
// message printed it in 310 digits; its Range cannot leave out its lower end.
inline CLI::Validator bounds(double min, bool strict, double max) {
    char rule[64];
    if (std::isfinite(max)) std::snprintf(rule, sizeof rule, "%s %g and <= %g", strict ? ">" : ">=", min, max);
    else std::snprintf(rule, sizeof rule, "%s %g", strict ? ">" : ">=", min);
    const std::string r = rule;
    return CLI::Validator(
        [min, strict, max, r](std::string& s) -> std::string {
            double v = 0;
            if (!cli_numbers_detail::whole_double(s, v)) return {};  // number() names it
            return (strict ? v > min : v >= min) && v <= max ? "" : "must be " + r + " (got " + s + ")";
        },
        r);
}
inline CLI::Validator at_least(double min) { return bounds(min, false, HUGE_VAL); }
inline CLI::Validator above(double min, double max = HUGE_VAL) { return bounds(min, true, max); }

// After every option of `app` and its subcommands is added, before app.parse(). Type names are
// CLI11's: FLOAT for float and double, INT and UINT for the signed and unsigned integers. The
// check goes first (CLI11's transform slot, which it leaves unchanged), so it runs before the
// option's range check; an option that maps words to numbers must therefore take a string. The
// check has no description, so --help is unchanged.
inline void refuse_malformed_numbers(CLI::App& app) {
    for (CLI::Option* o : app.get_options()) {
        cli_numbers_detail::Kind k = cli_numbers_detail::Kind::Float;
        if (!cli_numbers_detail::kind_of(o->get_type_name(), k)) continue;
        o->transform(CLI::Validator([k](std::string& s) { return cli_numbers_detail::number(k, s); }, ""));
    }
    for (CLI::App* sub : app.get_subcommands({})) refuse_malformed_numbers(*sub);
}

}  // namespace rtdyna::fw
