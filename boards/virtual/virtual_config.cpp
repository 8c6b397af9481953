// [virtual] section of a board TOML file.
#include "boards/virtual/virtual_config.hpp"

#include <cmath>
#include <cstdio>
#include <tuple>

#include "boards/board_config.hpp"
#include "boards/text_file.hpp"
#include "boards/toml_text.hpp"

namespace rtdyna::boards {

std::string delay_problem(int64_t delay_ns, int64_t tick_ns) {
    const int64_t ticks = delay_ns / tick_ns;
    if (delay_ns >= 0 && ticks <= kMaxDelayTicks) return "";
    char why[160];
    std::snprintf(why, sizeof why, "a delay of %g ms is %lld ticks of %g us; the board holds at most %d (%g ms at this tick)",
                  delay_ns / 1e6, static_cast<long long>(ticks), tick_ns / 1e3, kMaxDelayTicks,
                  kMaxDelayTicks * (tick_ns / 1e6));
    return why;
}

std::string load_virtual_config(const std::string& path, VirtualConfig& vc, int state_dim, bool* initial_given) {
    std::string text, err;
    if (!read_text_file(path, text, err)) return err;
    return parse_virtual_config(text, path, vc, state_dim, initial_given);
}

std::string parse_virtual_config(const std::string& text, const std::string& path, VirtualConfig& vc, int state_dim,
                                 bool* initial_given) {
    if (initial_given) *initial_given = false;
    toml::table t;
    if (auto e = parse_toml(text, path, t)) return *e;
    const toml::node* section = t.get("virtual");
    if (!section) return "";
    const toml::table* v = section->as_table();
    if (!v) return path + ": virtual: expected a table";
    if (auto e = unknown_key(*v,
                             {"tick_us", "encoder_cpr", "linear_counts_per_m", "pos_noise", "vel_noise", "delay_ms",
                              "seed", "initial"},
                             "virtual."))
        return path + ": " + *e;
    // Finite and in [min, max], so that the conversions to integers below are defined.
    auto num = [&](const char* key, double& out, double min, double max) -> bool {
        const toml::node* n = v->get(key);
        if (!n) return true;
        double d = 0;
        if (!finite_number(*n, d) || !(d >= min && d <= max)) return false;
        out = d;
        return true;
    };
    constexpr double kBig = 1e12;
    double tick_us = vc.tick_ns / 1e3, delay_ms = vc.delay_ns / 1e6, seed = double(vc.seed);
    for (auto [key, ref, min, max] : {std::tuple<const char*, double*, double, double>{"tick_us", &tick_us, kMinTickUs, kMaxTickUs},
                                      {"encoder_cpr", &vc.encoder_cpr, 0, kBig},
                                      {"linear_counts_per_m", &vc.linear_counts_per_m, 0, kBig},
                                      {"pos_noise", &vc.pos_noise, 0, kBig},
                                      {"vel_noise", &vc.vel_noise, 0, kBig},
                                      {"delay_ms", &delay_ms, 0, kMaxDelayMs},
                                      {"seed", &seed, 0, 0x1p63}}) {
        if (!num(key, *ref, min, max)) {
            char range[64];
            std::snprintf(range, sizeof range, "a number >= %g and at most %g", min, max);
            return path + ": virtual." + key + ": expected " + range;
        }
    }
    vc.tick_ns = static_cast<int64_t>(tick_us * 1e3);
    vc.delay_ns = static_cast<int64_t>(delay_ms * 1e6);
    if (const std::string why = delay_problem(vc.delay_ns, vc.tick_ns); !why.empty())
        return path + ": virtual.delay_ms with virtual.tick_us: " + why;
    if (seed != std::floor(seed)) return path + ": virtual.seed: expected a whole number";
    vc.seed = static_cast<uint64_t>(seed);
    if (const toml::node* n = v->get("initial")) {
        const toml::array* a = n->as_array();
        const std::size_t want = state_dim > 0 ? static_cast<std::size_t>(state_dim) : 0;
        if (!a || a->size() == 0 || a->size() > static_cast<std::size_t>(kMaxStateDim) || (want && a->size() != want))
            return path + ": virtual.initial: expected " +
                   (want ? std::to_string(want) + " numbers (the board's state)" : "1.." + std::to_string(kMaxStateDim) + " numbers");
        for (std::size_t i = 0; i < a->size(); ++i) {
            if (!finite_number((*a)[i], vc.initial[i]))
                return path + ": virtual.initial: element " + std::to_string(i) + " is not a finite number";
        }
        if (initial_given) *initial_given = true;
    }
    return "";
}

}  // namespace rtdyna::boards
