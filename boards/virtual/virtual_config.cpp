// [virtual] section of a board TOML file.
#include "boards/virtual/virtual_config.hpp"

#include <cmath>
#include <cstdio>
#include <tuple>

#include "boards/board_config.hpp"
#include "boards/toml_text.hpp"

namespace rtdyna::boards {

std::string load_virtual_config(const std::string& path, VirtualConfig& vc) {
    std::string text, err;
    if (!read_text_file(path, text, err)) return err;
    return parse_virtual_config(text, path, vc);
}

std::string parse_virtual_config(const std::string& text, const std::string& path, VirtualConfig& vc) {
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
    // Finite, >= 0 and at most `max`, so that the conversions to integers below are defined.
    auto num = [&](const char* key, double& out, double max) -> bool {
        const toml::node* n = v->get(key);
        if (!n) return true;
        double d = 0;
        if (!finite_number(*n, d) || !(d >= 0 && d <= max)) return false;
        out = d;
        return true;
    };
    constexpr double kBig = 1e12;
    double tick_us = vc.tick_ns / 1e3, delay_ms = vc.delay_ns / 1e6, seed = double(vc.seed);
    for (auto [key, ref, max] :
         {std::tuple<const char*, double*, double>{"tick_us", &tick_us, 1e6}, {"encoder_cpr", &vc.encoder_cpr, kBig},
          {"linear_counts_per_m", &vc.linear_counts_per_m, kBig}, {"pos_noise", &vc.pos_noise, kBig},
          {"vel_noise", &vc.vel_noise, kBig}, {"delay_ms", &delay_ms, 1e6}, {"seed", &seed, 0x1p63}}) {
        if (!num(key, *ref, max)) {
            char most[32];
            std::snprintf(most, sizeof most, "%g", max);
            return path + ": virtual." + key + ": expected a number >= 0 and at most " + most;
        }
    }
    if (tick_us < 50) return path + ": virtual.tick_us: must be >= 50";
    vc.tick_ns = static_cast<int64_t>(tick_us * 1e3);
    vc.delay_ns = static_cast<int64_t>(delay_ms * 1e6);
    // The board keeps kMaxDelayTicks of history: a longer delay cannot be played back as asked.
    if (vc.delay_ns / vc.tick_ns > kMaxDelayTicks)
        return path + ": virtual.delay_ms: at most " + std::to_string(kMaxDelayTicks) + " ticks of tick_us";
    if (seed != std::floor(seed)) return path + ": virtual.seed: expected a whole number";
    vc.seed = static_cast<uint64_t>(seed);
    if (const toml::node* n = v->get("initial")) {
        const toml::array* a = n->as_array();
        if (!a || a->size() > static_cast<std::size_t>(kMaxStateDim)) return path + ": virtual.initial: expected up to 6 numbers";
        for (std::size_t i = 0; i < a->size(); ++i) {
            if (!finite_number((*a)[i], vc.initial[i]))
                return path + ": virtual.initial: element " + std::to_string(i) + " is not a finite number";
        }
    }
    return "";
}

}  // namespace rtdyna::boards
