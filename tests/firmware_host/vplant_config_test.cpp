// Board TOML files (docs/protocols.md): overrides of the wiring defaults and of the virtual
// board's realism, and one-line errors naming file and key.
#include "boards/board_config.hpp"
#include "boards/virtual/virtual_config.hpp"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <CppUTest/TestHarness.h>

using namespace rtdyna::boards;

namespace {
std::string write_tmp(const std::string& text) {
    char name[] = "/tmp/vplant_cfg_XXXXXX";
    const int fd = mkstemp(name);
    if (fd >= 0) close(fd);
    std::ofstream(name) << text;
    return name;
}
}  // namespace

TEST_GROUP(VplantConfig) {};

TEST(VplantConfig, a_toml_file_overrides_wiring_timing_and_realism) {
    const std::string path = write_tmp(R"(
protocol = "rig"
node = 9
state_period_ms = 2
watchdog_ms = 100
action_max = [2.5]
[[axis]]
scale = 100.0
[[axis]]
scale = 200.0
[virtual]
encoder_cpr = 1024
pos_noise = 0.001
delay_ms = 4
initial = [0.0, 0.0, 3.0, 0.0]
)");
    BoardConfig cfg;
    CHECK(default_board_config("cartpole", Protocol::Rig, cfg));
    CHECK_EQUAL(std::string(""), load_board_config(path, cfg));
    CHECK_EQUAL(9, cfg.node);
    CHECK_EQUAL(2'000'000, cfg.state_period_ns);
    CHECK_EQUAL(100'000'000, cfg.watchdog_ns);
    DOUBLES_EQUAL(2.5, cfg.action_max[0], 0.0);
    DOUBLES_EQUAL(200.0, cfg.axis[1].scale, 0.0);
    VirtualConfig vc;
    CHECK_EQUAL(std::string(""), load_virtual_config(path, vc));
    DOUBLES_EQUAL(1024, vc.encoder_cpr, 0.0);
    DOUBLES_EQUAL(0.001, vc.pos_noise, 0.0);
    CHECK_EQUAL(4'000'000, vc.delay_ns);
    DOUBLES_EQUAL(3.0, vc.initial[2], 0.0);
    std::remove(path.c_str());
}

TEST(VplantConfig, bad_files_and_keys_are_named_in_one_line) {
    BoardConfig cfg;
    CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
    std::string path = write_tmp("protocol = \"can-open\"\n");
    std::string err = load_board_config(path, cfg);
    CHECK(err.find("protocol") != std::string::npos);
    std::remove(path.c_str());
    path = write_tmp("node = 300\n");
    err = load_board_config(path, cfg);
    CHECK(err.find("node") != std::string::npos);
    std::remove(path.c_str());
    path = write_tmp("[[axis]]\nscale = 1\n[[axis]]\nscale = 2\n");  // the pendulum has one axis
    err = load_board_config(path, cfg);
    CHECK(err.find("axis") != std::string::npos);
    std::remove(path.c_str());
    path = write_tmp("action_min = [5.0]\n");  // above action_max
    err = load_board_config(path, cfg);
    CHECK(err.find("action_min") != std::string::npos);
    std::remove(path.c_str());
    path = write_tmp("node = = 3\n");
    err = load_board_config(path, cfg);
    CHECK(err.find(path) == 0);
    CHECK(err.find('\n') == std::string::npos);
    std::remove(path.c_str());
    VirtualConfig vc;
    path = write_tmp("[virtual]\npos_noise = -1\n");
    err = load_virtual_config(path, vc);
    CHECK(err.find("pos_noise") != std::string::npos);
    std::remove(path.c_str());
}

TEST(VplantConfig, numbers_that_would_wrap_or_overflow_when_narrowed_are_refused_by_key) {
    const struct {
        const char* board;
        Protocol protocol;
        const char* text;
        const char* key;
    } cases[] = {
        {"twolink", Protocol::Dynamixel, "[[axis]]\nservo_id = 300\n[[axis]]\nservo_id = 2\n", "servo_id"},  // was 44
        {"pendulum", Protocol::Odrive, "[[axis]]\nodrive_node = 64.5\n", "odrive_node"},
        {"pendulum", Protocol::Odrive, "odrive_actuator_node = [300]\n", "odrive_actuator_node"},
        {"pendulum", Protocol::Rig, "node = 1e300\n", "node"},
        {"pendulum", Protocol::Rig, "watchdog_ms = inf\n", "watchdog_ms"},
        {"pendulum", Protocol::Rig, "stale_limit_polls = -1\n", "stale_limit_polls"},
        {"pendulum", Protocol::Rig, "action_max = [nan]\n", "action_max"},
        {"pendulum", Protocol::Rig, "[[axis]]\nscale = inf\n", "scale"},
    };
    for (const auto& c : cases) {
        BoardConfig cfg;
        CHECK(default_board_config(c.board, c.protocol, cfg));
        const std::string err = parse_board_config(c.text, "b.toml", cfg);
        CHECK_TEXT(err.rfind("b.toml", 0) == 0 && err.find(c.key) != std::string::npos, (c.text + (" -> " + err)).c_str());
    }
    const struct {
        const char* text;
        const char* key;
    } virtuals[] = {
        {"[virtual]\ntick_us = inf\n", "tick_us"},
        {"[virtual]\ntick_us = nan\n", "tick_us"},
        {"[virtual]\nseed = 1e30\n", "seed"},
        {"[virtual]\nseed = 2.5\n", "seed"},
        {"[virtual]\ntick_us = 1000\ndelay_ms = 300\n", "delay_ms"},  // 300 ticks: was cut to 255
        {"[virtual]\ninitial = [0.0, nan]\n", "initial"},
    };
    for (const auto& v : virtuals) {
        VirtualConfig vc;
        const std::string err = parse_virtual_config(v.text, "v.toml", vc);
        CHECK_TEXT(err.rfind("v.toml", 0) == 0 && err.find(v.key) != std::string::npos, (v.text + (" -> " + err)).c_str());
    }
    VirtualConfig vc;
    CHECK_EQUAL(std::string(""), parse_virtual_config("[virtual]\ntick_us = 1000\ndelay_ms = 255\n", "v.toml", vc));
    CHECK_EQUAL(255'000'000, vc.delay_ns);
}

TEST(VplantConfig, text_that_trips_the_toml_library_itself_is_a_syntax_error_not_an_abort) {
    // toml++ 3.3.0 asserted on the first and aborted vplant; the second and third reached its
    // TOML_UNREACHABLE (undefined behaviour, seen under SAN=undefined). Found by board_config_toml_fuzz.
    BoardConfig cfg;
    CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
    std::string err = parse_board_config("node = 2\n[[ = 1\n", "b.toml", cfg);
    CHECK_TEXT(err.rfind("b.toml: not valid TOML", 0) == 0, err.c_str());
    for (const char* text : {"watchdog_ms = 2\xcb\x9e\n", "protocol = \"\"\"\\\n\xc2\xa7\"\"\"\n"}) {
        err = parse_board_config(text, "b.toml", cfg);
        CHECK_TEXT(err.rfind("b.toml", 0) == 0 && err.find('\n') == std::string::npos, err.c_str());
    }
    VirtualConfig vc;
    err = parse_virtual_config("[[ = 1\n", "v.toml", vc);
    CHECK_TEXT(err.rfind("v.toml", 0) == 0 && err.find('\n') == std::string::npos, err.c_str());
}

TEST(VplantConfig, an_unknown_key_is_refused_by_name_so_a_typo_never_keeps_a_default) {
    BoardConfig cfg;
    CHECK(default_board_config("cartpole", Protocol::Rig, cfg));
    for (const char* text : {"watchdog_mss = 100\n", "[[axis]]\nscael = 2\n[[axis]]\nscale = 1\n", "[virtul]\nseed = 2\n"}) {
        const std::string err = parse_board_config(text, "b.toml", cfg);
        CHECK_TEXT(err.rfind("b.toml", 0) == 0 && err.find("unknown key") != std::string::npos, err.c_str());
    }
    VirtualConfig vc;
    const std::string err = parse_virtual_config("[virtual]\ntick_ms = 1\n", "v.toml", vc);
    CHECK_TEXT(err.rfind("v.toml", 0) == 0 && err.find("virtual.tick_ms") != std::string::npos, err.c_str());
}

TEST(VplantConfig, the_board_loader_of_both_programs_refuses_a_virtual_table_vplant_refuses) {
    // rtdyna reads the file with parse_board_config only: it accepted all three.
    for (const char* table : {"tick_us = 10", "delay_ms = 1000", "seed = -1", "initial = [1.0, 0.0, 0.0]"}) {
        BoardConfig cfg;
        CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
        const std::string text = std::string("[virtual]\n") + table + "\n";
        const std::string key = std::string("virtual.") + std::string(table).substr(0, std::string(table).find(' '));
        const std::string err = parse_board_config(text, "b.toml", cfg);
        CHECK_TEXT(err.rfind("b.toml", 0) == 0 && err.find(key) != std::string::npos, (text + " -> " + err).c_str());
    }
}

TEST(VplantConfig, timing_outside_its_documented_bounds_is_refused_by_key) {
    const struct {
        const char* text;
        const char* key;
    } cases[] = {
        {"state_period_ms = 1e6\n", "state_period_ms"},  // ran with 0 episodes and exit 0
        {"state_period_ms = 0.01\n", "state_period_ms"},
        {"state_period_ms = 21\n", "state_period_ms"},
        {"heartbeat_period_ms = 5\n", "heartbeat_period_ms"},
        {"heartbeat_period_ms = 2000\nheartbeat_timeout_ms = 5000\n", "heartbeat_period_ms"},
        {"watchdog_ms = 10\n", "watchdog_ms"},
        {"watchdog_ms = 1e5\n", "watchdog_ms"},
        {"heartbeat_timeout_ms = 1e6\n", "heartbeat_timeout_ms"},
        {"heartbeat_timeout_ms = 150\n", "heartbeat_timeout_ms"},  // below twice the 100 ms period
        {"stale_limit_polls = 1e6\n", "stale_limit_polls"},
        {"serial_timeout_us = 1e7\n", "serial_timeout_us"},
        {"serial_timeout_us = 1\n", "serial_timeout_us"},
    };
    for (const auto& c : cases) {
        BoardConfig cfg;
        CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
        const std::string err = parse_board_config(c.text, "b.toml", cfg);
        CHECK_TEXT(err.rfind("b.toml", 0) == 0 && err.find(c.key) != std::string::npos, (c.text + (" -> " + err)).c_str());
    }
    BoardConfig cfg;
    CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
    CHECK_EQUAL(std::string(""), parse_board_config("state_period_ms = 20\nwatchdog_ms = 100\nheartbeat_period_ms = 10\n"
                                                    "heartbeat_timeout_ms = 20\nserial_timeout_us = 20000\n",
                                                    "b.toml", cfg));
    CHECK_EQUAL(20'000'000, cfg.state_period_ns);
}

TEST(VplantConfig, a_protocol_in_the_file_starts_from_that_protocols_defaults_of_the_board) {
    BoardConfig cfg;
    CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
    CHECK_EQUAL(std::string(""), parse_board_config("protocol = \"odrive\"\n", "b.toml", cfg));
    CHECK(cfg.protocol == Protocol::Odrive);
    DOUBLES_EQUAL(6.283185307179586, cfg.axis[0].scale, 1e-12);  // units per turn, not 651.9 counts per rad
    CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
    const std::string err = parse_board_config("protocol = \"dynamixel\"\n", "b.toml", cfg);
    CHECK_TEXT(err.find("b.toml: protocol") == 0 && err.find("pendulum") != std::string::npos, err.c_str());
}

TEST(VplantConfig, the_delay_rule_counts_whole_ticks_of_the_board) {
    CHECK_EQUAL(std::string(""), delay_problem(255'000'000, 1'000'000));
    CHECK_EQUAL(std::string(""), delay_problem(12'799'999, 50'000));  // 255.99 ticks: 255 held
    const std::string why = delay_problem(100'000'000, 50'000);
    CHECK_TEXT(why.find("2000 ticks") != std::string::npos && why.find("255") != std::string::npos, why.c_str());
}
