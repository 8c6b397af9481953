// libFuzzer harness: a board TOML file (the rig's wiring and scaling, and vplant's [virtual]
// section) on arbitrary text, over the defaults of a rig chosen by the first byte. Whatever is
// accepted must be a config the drivers and virtual boards can run with: validate() passes, and
// every integer field came in range rather than wrapped.
// fuzz-links: boards/board.cpp boards/board_config.cpp boards/board_config_toml.cpp boards/toml_text.cpp boards/text_file.cpp boards/virtual/virtual_config.cpp
// fuzz-max-len: 2048
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "boards/board_config.hpp"
#include "boards/virtual/virtual_config.hpp"

using namespace rtdyna::boards;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    static const struct {
        const char* board;
        Protocol protocol;
    } kRigs[] = {{"pendulum", Protocol::Rig},       {"pendulum", Protocol::Odrive}, {"cartpole", Protocol::Rig},
                 {"cartdoublepole", Protocol::Rig}, {"twolink", Protocol::Dynamixel}};
    const auto& rig = kRigs[data[0] % (sizeof kRigs / sizeof kRigs[0])];
    const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);

    BoardConfig cfg;
    if (!default_board_config(rig.board, rig.protocol, cfg)) std::abort();
    const std::string err = parse_board_config(text, "fuzz.toml", cfg);
    if (!err.empty()) {
        if (err.rfind("fuzz.toml", 0) != 0 || err.find('\n') != std::string::npos) std::abort();  // one named line
    } else {
        if (!validate(cfg).empty() || cfg.node > 127) std::abort();
        if (cfg.state_period_ns <= 0 || cfg.heartbeat_period_ns <= 0 || cfg.watchdog_ns <= 0 ||
            cfg.heartbeat_timeout_ns <= 0)
            std::abort();
        for (int j = 0; j < cfg.action_dim; ++j)
            if (!std::isfinite(cfg.action_min[j]) || !std::isfinite(cfg.action_max[j]) ||
                cfg.odrive_actuator_node[j] > 63)
                std::abort();
    }

    VirtualConfig vc;
    const std::string verr = parse_virtual_config(text, "fuzz.toml", vc);
    if (!verr.empty()) {
        if (verr.rfind("fuzz.toml", 0) != 0 || verr.find('\n') != std::string::npos) std::abort();
        return 0;
    }
    if (vc.tick_ns < 50'000 || vc.delay_ns < 0 || vc.delay_ns / vc.tick_ns > kMaxDelayTicks) std::abort();
    for (double x : vc.initial)
        if (!std::isfinite(x)) std::abort();
    return 0;
}
