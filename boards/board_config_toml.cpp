// BoardConfig overrides from a TOML file (keys in docs/protocols.md). Setup only.
#include <cmath>
#include <cstdio>

#include "boards/board_config.hpp"
#include "boards/text_file.hpp"
#include "boards/toml_text.hpp"
#include "boards/virtual/virtual_config.hpp"

namespace rtdyna::boards {
namespace {

std::string where(const std::string& path, const std::string& key) { return path + ": " + key; }

bool number(const toml::table& t, const char* key, double& out, std::string& err, const std::string& path) {
    const toml::node* n = t.get(key);
    if (!n || finite_number(*n, out)) return true;
    err = where(path, key) + ": expected a finite number";
    return false;
}

// A whole number in [lo, hi], checked before it is narrowed (a 300 must not become a node 44).
template <class T>
bool integer(const toml::table& t, const char* key, T& out, double lo, double hi, std::string& err,
             const std::string& path) {
    const toml::node* n = t.get(key);
    if (!n) return true;
    double v = 0;
    if (finite_number(*n, v) && v == std::floor(v) && v >= lo && v <= hi) {
        out = static_cast<T>(v);
        return true;
    }
    char range[64];
    std::snprintf(range, sizeof range, "%.0f..%.0f", lo, hi);
    err = where(path, key) + ": expected a whole number in " + range;
    return false;
}

bool array(const toml::table& t, const char* key, double* out, int cap, std::string& err, const std::string& path) {
    const toml::node* n = t.get(key);
    if (!n) return true;
    const toml::array* a = n->as_array();
    if (!a || a->size() == 0 || a->size() > static_cast<std::size_t>(cap)) {
        err = where(path, key) + ": expected an array of 1.." + std::to_string(cap) + " numbers";
        return false;
    }
    for (std::size_t i = 0; i < a->size(); ++i)
        if (!finite_number((*a)[i], out[i])) {
            err = where(path, key) + ": element " + std::to_string(i) + " is not a finite number";
            return false;
        }
    return true;
}

}  // namespace

std::string load_board_config(const std::string& path, BoardConfig& cfg) {
    std::string text, err;
    if (!read_text_file(path, text, err)) return err;
    return parse_board_config(text, path, cfg);
}

std::string parse_board_config(const std::string& text, const std::string& path, BoardConfig& cfg) {
    toml::table t;
    if (auto e = parse_toml(text, path, t)) return *e;
    std::string err;
    // [virtual] is vplant's (parse_virtual_config).
    if (auto e = unknown_key(t,
                             {"protocol", "node", "state_period_ms", "heartbeat_period_ms", "watchdog_ms",
                              "heartbeat_timeout_ms", "stale_limit_polls", "serial_timeout_us", "action_min",
                              "action_max", "action_gain", "odrive_actuator_node", "axis", "virtual"},
                             ""))
        return path + ": " + *e;
    if (const toml::node* p = t.get("protocol")) {
        auto s = p->value<std::string>();
        Protocol proto = cfg.protocol;
        if (!s || !parse_protocol(*s, proto)) return where(path, "protocol") + ": expected rig, odrive or dynamixel";
        // Scales and node ids mean different things per protocol: the other keys apply over the
        // defaults of the file's protocol, not over those of the one it replaces.
        if (proto != cfg.protocol && !default_board_config(cfg.board, proto, cfg))
            return where(path, "protocol") + ": the " + cfg.board + " board does not speak the " + to_string(proto) + " protocol";
    }
    // [virtual] is vplant's, but the file is one: both programs refuse the same files.
    VirtualConfig unused;
    if (const std::string e = parse_virtual_config(text, path, unused, cfg.state_dim); !e.empty()) return e;
    // Periods a control loop can run with (docs/protocols.md gives the reasons for each bound);
    // the bounds also keep the nanoseconds far inside an int64_t.
    auto ms_key = [&](const char* key, int64_t& out, double lo, double hi) {
        if (!t.get(key)) return true;
        double ms = 0;
        if (!number(t, key, ms, err, path)) return false;
        if (!(ms >= lo && ms <= hi)) {
            char range[96];
            std::snprintf(range, sizeof range, ": expected %g..%g ms, got %g", lo, hi, ms);
            err = where(path, key) + range;
            return false;
        }
        out = static_cast<int64_t>(ms * 1e6);
        return true;
    };
    if (!integer(t, "node", cfg.node, 0, 127, err, path)) return err;
    if (!ms_key("state_period_ms", cfg.state_period_ns, 0.5, 20) ||
        !ms_key("heartbeat_period_ms", cfg.heartbeat_period_ns, 10, 1000) ||
        !ms_key("watchdog_ms", cfg.watchdog_ns, 100, 1000) ||
        !ms_key("heartbeat_timeout_ms", cfg.heartbeat_timeout_ns, 20, 10'000))
        return err;
    if (!integer(t, "stale_limit_polls", cfg.stale_limit_polls, 0, 1000, err, path) ||
        !integer(t, "serial_timeout_us", cfg.serial_timeout_us, 500, 20'000, err, path) ||
        !array(t, "action_min", cfg.action_min, kMaxActionDim, err, path) ||
        !array(t, "action_max", cfg.action_max, kMaxActionDim, err, path) ||
        !array(t, "action_gain", cfg.action_gain, kMaxActionDim, err, path))
        return err;
    double nodes[kMaxActionDim] = {cfg.odrive_actuator_node[0] * 1.0, cfg.odrive_actuator_node[1] * 1.0};
    if (!array(t, "odrive_actuator_node", nodes, kMaxActionDim, err, path)) return err;
    for (int j = 0; j < kMaxActionDim; ++j) {
        if (nodes[j] != std::floor(nodes[j]) || nodes[j] < 0 || nodes[j] > 63)
            return where(path, "odrive_actuator_node") + ": element " + std::to_string(j) +
                   " is not a node 0..63";
        cfg.odrive_actuator_node[j] = static_cast<uint8_t>(nodes[j]);
    }
    if (const toml::node* n = t.get("axis")) {
        const toml::array* a = n->as_array();
        if (!a || a->size() != static_cast<std::size_t>(cfg.axes))
            return where(path, "axis") + ": expected " + std::to_string(cfg.axes) + " [[axis]] tables for " + cfg.board;
        for (std::size_t i = 0; i < a->size(); ++i) {
            const toml::table* at = (*a)[i].as_table();
            if (!at) return where(path, "axis") + ": element " + std::to_string(i) + " is not a table";
            if (auto e = unknown_key(*at, {"scale", "odrive_node", "servo_id"}, "axis.")) return path + ": " + *e;
            if (!number(*at, "scale", cfg.axis[i].scale, err, path) ||
                !integer(*at, "odrive_node", cfg.axis[i].odrive_node, 0, 63, err, path) ||
                !integer(*at, "servo_id", cfg.axis[i].servo_id, 0, 253, err, path))
                return err;
        }
    }
    const std::string v = validate(cfg);
    return v.empty() ? "" : path + ": " + v;
}

}  // namespace rtdyna::boards
