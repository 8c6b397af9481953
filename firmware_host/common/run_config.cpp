// TOML layer of the run configuration (toml++). Every key is looked up in a fixed schema: an
// unknown key or table is an error naming it and the file, so a typo never silently runs a rig
// with a default.
#include "firmware_host/common/run_config.hpp"

#include <algorithm>
#include <functional>
#include <numbers>
#include <sstream>
#include <vector>

#include "boards/text_file.hpp"
#include "boards/toml_text.hpp"
#include "firmware_host/common/output_file.hpp"
#include "learner/test_trial_data_names.hpp"

namespace rtdyna::fw {

const char* to_string(ConfigError::Kind k) noexcept {
    switch (k) {
        case ConfigError::Kind::FileUnreadable: return "FileUnreadable";
        case ConfigError::Kind::Syntax: return "Syntax";
        case ConfigError::Kind::UnknownKey: return "UnknownKey";
        case ConfigError::Kind::WrongType: return "WrongType";
        case ConfigError::Kind::OutOfRange: return "OutOfRange";
        case ConfigError::Kind::BadValue: return "BadValue";
        case ConfigError::Kind::UnknownBoard: return "UnknownBoard";
    }
    return "?";
}

const char* to_string(Algo a) noexcept {
    switch (a) {
        case Algo::Dyna: return "dyna";
        case Algo::Sarsa: return "sarsa";
        case Algo::Llfqi: return "llfqi";
    }
    return "?";
}

std::optional<Algo> parse_algo(const std::string& s) noexcept {
    if (s == "dyna") return Algo::Dyna;
    if (s == "sarsa") return Algo::Sarsa;
    if (s == "llfqi") return Algo::Llfqi;
    return std::nullopt;
}

std::optional<ConfigError> apply_board_defaults(Config& cfg, const std::string& board) {
    constexpr double pi = std::numbers::pi;
    LimitsConfig l;  // unlimited
    if (board == "pendulum") {
        // Section V-A1: u in {-3, 0, 3} V. The weight reaches ~22 rad/s falling from the top;
        // well above that the plate is spinning, not swinging.
        l.actuators = 1, l.joints = 1;
        l.command_max = {3.0, kUnlimited};
        l.velocity_max = {40.0, kUnlimited, kUnlimited};
    } else if (board == "twolink") {
        // Section V-B2: the real arm's workspace [-1.25, 1.25] rad with penalty -100 (Section V-A2
        // torques 1.5 and 1 Nm).
        l.actuators = 2, l.joints = 2;
        l.command_max = {1.5, 1.0};
        l.position_min = {-1.25, -1.25, -kUnlimited};
        l.position_max = {1.25, 1.25, kUnlimited};
        l.velocity_max = {4 * pi, 4 * pi, kUnlimited};
        l.penalty = -100.0;
    } else if (board == "cartpole") {
        // Section V-A4: F = +-10 N, track [-2.4, 2.4] m ends the trial with -1e4; the safety limit
        // sits just beyond the task's so the task's own termination comes first.
        l.actuators = 1, l.joints = 2;
        l.command_max = {10.0, kUnlimited};
        l.position_min = {-2.5, -kUnlimited, -kUnlimited};
        l.position_max = {2.5, kUnlimited, kUnlimited};
        l.velocity_max = {10.0, 8 * pi, kUnlimited};
    } else if (board == "cartdoublepole") {
        // Section V-A3: track [-2.4, 2.4] m, poles within 0.7 rad end the episode (task's).
        l.actuators = 1, l.joints = 3;
        l.command_max = {10.0, kUnlimited};
        l.position_min = {-2.5, -kUnlimited, -kUnlimited};
        l.position_max = {2.5, kUnlimited, kUnlimited};
        l.velocity_max = {10.0, 8 * pi, 8 * pi};
    } else {
        return ConfigError{ConfigError::Kind::UnknownBoard,
                           "unknown board '" + boards::one_line(board) + "' (known: pendulum, twolink, cartpole, cartdoublepole)"};
    }
    cfg.run.board = board;
    cfg.limits = l;
    return std::nullopt;
}

namespace {

const char* type_name(const toml::node& n) {
    switch (n.type()) {
        case toml::node_type::string: return "string";
        case toml::node_type::integer: return "integer";
        case toml::node_type::floating_point: return "float";
        case toml::node_type::boolean: return "boolean";
        case toml::node_type::array: return "array";
        case toml::node_type::table: return "table";
        default: return "date/time";
    }
}

// Reads one table against its schema; the first problem becomes the error.
class TableReader {
public:
    TableReader(const toml::table& t, std::string table_name, const std::string& source)
        : t_(t), name_(std::move(table_name)), source_(source) {}

    std::optional<ConfigError> error;

    void number(const char* key, double& out, double lo, double hi, bool lo_open = false) {
        const toml::node* n = take(key);
        if (!n || error) return;
        double v;
        if (auto i = n->as_integer()) v = static_cast<double>(i->get());
        else if (auto f = n->as_floating_point()) v = f->get();
        else return wrong_type(key, "a number", *n);
        check_range(key, v, lo, hi, lo_open);
        if (!error) out = v;
    }
    void optional_number(const char* key, std::optional<double>& out, double lo, double hi, bool lo_open = false) {
        double v = 0;
        if (!t_.get(key)) { take(key); return; }
        number(key, v, lo, hi, lo_open);
        if (!error) out = v;
    }
    template <typename Int>
    void integer(const char* key, Int& out, int64_t lo, int64_t hi) {
        const toml::node* n = take(key);
        if (!n || error) return;
        auto i = n->as_integer();
        if (!i) return wrong_type(key, "an integer", *n);
        const int64_t v = i->get();
        if (v < lo || v > hi) {
            error = ConfigError{ConfigError::Kind::OutOfRange,
                                where(key) + " = " + std::to_string(v) + " is out of range [" + std::to_string(lo) +
                                    ", " + std::to_string(hi) + "]"};
            return;
        }
        out = static_cast<Int>(v);
    }
    void boolean(const char* key, bool& out) {
        const toml::node* n = take(key);
        if (!n || error) return;
        auto b = n->as_boolean();
        if (!b) return wrong_type(key, "a boolean", *n);
        out = b->get();
    }
    void string(const char* key, std::string& out) {
        const toml::node* n = take(key);
        if (!n || error) return;
        auto s = n->as_string();
        if (!s) return wrong_type(key, "a string", *n);
        out = s->get();
    }
    // A string that must be one of choices; set(value) maps it.
    void choice(const char* key, const std::vector<std::string>& choices, const std::function<void(const std::string&)>& set) {
        std::string s;
        const bool present = t_.get(key) != nullptr;
        string(key, s);
        if (!present || error) return;
        for (const auto& c : choices)
            if (c == s) { set(s); return; }
        std::string list;
        for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
        error = ConfigError{ConfigError::Kind::BadValue, where(key) + " = \"" + s + "\" is not one of: " + list};
    }
    // An array of exactly `count` numbers, one per `what` of the board (entries past count are
    // not used). lo_open: lo is out of range too.
    template <std::size_t N>
    void numbers(const char* key, std::array<double, N>& out, int count, const char* what, double lo, double hi,
                 bool lo_open = false) {
        const toml::node* n = take(key);
        if (!n || error) return;
        auto a = n->as_array();
        if (!a) return wrong_type(key, "an array of numbers", *n);
        if (a->size() != static_cast<std::size_t>(count)) {
            error = ConfigError{ConfigError::Kind::OutOfRange, where(key) + " has " + std::to_string(a->size()) +
                                                                   " entries: the board has " + std::to_string(count) +
                                                                   " " + what + (count == 1 ? "" : "s")};
            return;
        }
        std::array<double, N> tmp = out;
        for (std::size_t i = 0; i < a->size(); ++i) {
            const toml::node& e = *a->get(i);
            double v;
            if (auto ii = e.as_integer()) v = static_cast<double>(ii->get());
            else if (auto f = e.as_floating_point()) v = f->get();
            else return wrong_type(key, "an array of numbers", e);
            const std::string k = std::string(key) + "[" + std::to_string(i) + "]";
            check_range(k.c_str(), v, lo, hi, lo_open);
            if (error) return;
            tmp[i] = v;
        }
        out = tmp;
    }

    // After every key was read: anything left over is unknown.
    void finish() {
        if (error) return;
        for (const auto& [k, v] : t_) {
            const std::string key(k.str());
            bool known = false;
            for (const auto& s : seen_) known = known || s == key;
            if (!known) {
                error = ConfigError{ConfigError::Kind::UnknownKey, "unknown key '" + qualified(key) + "' in " + source_};
                return;
            }
        }
    }

private:
    const toml::node* take(const char* key) {
        seen_.emplace_back(key);
        return t_.get(key);
    }
    std::string qualified(const std::string& key) const { return name_.empty() ? key : name_ + "." + key; }
    std::string where(const char* key) const { return "'" + qualified(key) + "' in " + source_; }
    void wrong_type(const char* key, const char* expected, const toml::node& got) {
        error = ConfigError{ConfigError::Kind::WrongType,
                            where(key) + " must be " + expected + ", not " + type_name(got)};
    }
    // lo_open: lo itself is out of range too.
    void check_range(const char* key, double v, double lo, double hi, bool lo_open = false) {
        if (std::isnan(v) || v < lo || (lo_open && v == lo) || v > hi) {
            std::ostringstream os;
            os << where(key) << " = " << v << " is out of range " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
            error = ConfigError{ConfigError::Kind::OutOfRange, os.str()};
        }
    }

    const toml::table& t_;
    std::string name_;
    const std::string& source_;
    std::vector<std::string> seen_;
};

std::optional<ConfigError> parse(const std::string& text, const std::string& source, toml::table& out) {
    if (auto e = boards::parse_toml(text, source, out)) return ConfigError{ConfigError::Kind::Syntax, *e};
    return std::nullopt;
}

}  // namespace

std::optional<std::string> peek_board(const std::string& text) {
    toml::table t;
    if (parse(text, "config", t)) return std::nullopt;
    if (auto b = t["run"]["board"].value<std::string>()) return *b;
    return std::string();
}

namespace {

std::optional<ConfigError> apply_keys(Config& cfg, const std::string& text, const std::string& source) {
    toml::table root;
    if (auto e = parse(text, source, root)) return e;
    constexpr double inf = kUnlimited;

    // Top level: only tables.
    for (const auto& [k, v] : root) {
        const std::string key(k.str());
        if (key != "run" && key != "limits" && key != "watchdog" && key != "reset" && key != "learner")
            return ConfigError{ConfigError::Kind::UnknownKey, "unknown key '" + key + "' in " + source +
                                                                  " (tables: run, limits, watchdog, reset, learner)"};
        if (!v.is_table())
            return ConfigError{ConfigError::Kind::WrongType, "'" + key + "' in " + source + " must be a table"};
    }

    if (auto* t = root["run"].as_table()) {
        TableReader r(*t, "run", source);
        // The board's defaults were applied by load_config before any file (see there).
        r.string("board", cfg.run.board);
        r.string("bus", cfg.run.bus);
        r.choice("algo", {"dyna", "sarsa", "llfqi"}, [&](const std::string& s) { cfg.run.algo = *parse_algo(s); });
        r.integer("planners", cfg.run.planners, -1, std::max(kMaxDynaPlanners, kMaxLlfqiEvaluators));
        r.integer("cpu", cfg.run.cpu, -1, 4095);
        r.integer("prio", cfg.run.prio, 1, 99);
        r.number("duration_s", cfg.run.duration_s, 0.0, 1e9);
        r.integer("tick_us", cfg.run.tick_us, 0, 10'000'000);
        if (const std::string m = tick_us_problem(cfg.run.tick_us); !r.error && !m.empty())
            return ConfigError{ConfigError::Kind::OutOfRange, "'run.tick_us' in " + source + " = " + m};
        r.string("log_dir", cfg.run.log_dir);
        r.string("resume", cfg.run.resume);
        r.string("summary_json", cfg.run.summary_json);
        if (!r.error && t->get("summary_json") && cfg.run.summary_json.empty())
            return ConfigError{ConfigError::Kind::BadValue,
                               "'run.summary_json' in " + source + " is empty (leave the key out for no JSON summary)"};
        r.integer("seed", cfg.run.seed, 0, INT64_MAX);
        r.boolean("best_effort", cfg.run.best_effort);
        r.number("checkpoint_every_s", cfg.run.checkpoint_every_s, 0.0, 1e9);
        r.integer("test_every", cfg.run.test_every, 1, 1'000'000);
        r.number("rise_threshold", cfg.run.rise_threshold, -inf, inf);
        r.integer("node_id", cfg.run.node_id, 0, 63);
        r.number("control_step_s", cfg.run.control_step_s, 0.0, 10.0);
        r.integer("table_bits", cfg.run.table_bits, 10, 28);
        r.string("board_config", cfg.run.board_config);
        r.boolean("virtual_board", cfg.run.virtual_board);
        r.finish();
        if (r.error) return r.error;
    }
    if (auto* t = root["limits"].as_table()) {
        TableReader r(*t, "limits", source);
        // A command or speed limit of 0 would stop every step: above 0.
        const int actuators = cfg.limits.actuators, joints = cfg.limits.joints;
        r.numbers("command_max", cfg.limits.command_max, actuators, "actuator", 0.0, inf, true);
        r.numbers("position_min", cfg.limits.position_min, joints, "joint", -inf, inf);
        r.numbers("position_max", cfg.limits.position_max, joints, "joint", -inf, inf);
        r.numbers("velocity_max", cfg.limits.velocity_max, joints, "joint", 0.0, inf, true);
        r.number("penalty", cfg.limits.penalty, -inf, inf);
        r.finish();
        if (r.error) return r.error;
    }
    if (auto* t = root["watchdog"].as_table()) {
        TableReader r(*t, "watchdog", source);
        r.integer("stale_cycles", cfg.watchdog.stale_cycles, 1, 1000);
        r.number("heartbeat_timeout_s", cfg.watchdog.heartbeat_timeout_s, 0.0, 60.0);
        r.choice("on_fault", {"wait", "exit"},
                 [&](const std::string& s) { cfg.watchdog.on_fault = s == "wait" ? OnFault::Wait : OnFault::Exit; });
        r.number("recovery_timeout_s", cfg.watchdog.recovery_timeout_s, 0.0, 1e6);
        r.integer("recovery_cycles", cfg.watchdog.recovery_cycles, 1, 100000);
        r.boolean("use_estop", cfg.watchdog.use_estop);
        r.finish();
        if (r.error) return r.error;
    }
    if (auto* t = root["reset"].as_table()) {
        TableReader r(*t, "reset", source);
        r.number("timeout_s", cfg.reset.timeout_s, 0.01, 600.0);
        // A tolerance of 0 is never met and a kp of 0 never moves the rig: every reset would
        // end in ResetTimeout.
        r.number("settle_velocity", cfg.reset.settle_velocity, 0.0, inf, true);
        r.number("settle_position", cfg.reset.settle_position, 0.0, inf, true);
        r.number("kp", cfg.reset.kp, 0.0, 1e6, true);
        r.number("kd", cfg.reset.kd, 0.0, 1e6);
        r.finish();
        if (r.error) return r.error;
    }
    if (auto* t = root["learner"].as_table()) {
        TableReader r(*t, "learner", source);
        r.optional_number("gamma", cfg.learner.gamma, 0.0, 1.0);
        r.optional_number("lambda", cfg.learner.lambda, 0.0, 1.0);
        r.optional_number("alpha", cfg.learner.alpha, 0.0, 1.0, true);  // a step size of 0 learns nothing
        r.optional_number("epsilon", cfg.learner.epsilon, 0.0, 1.0);
        r.optional_number("planning_alpha_ratio", cfg.learner.planning_alpha_ratio, 0.0, 1.0);
        std::vector<std::string> names;
        for (const auto& c : learner::kTestTrialDataNames) names.emplace_back(c.name);
        r.choice("model_from_tests", names, [&](const std::string& s) {
            for (const auto& c : learner::kTestTrialDataNames)
                if (s == c.name) cfg.learner.model_from_tests = c.value;
        });
        r.finish();
        if (r.error) return r.error;
    }
    return std::nullopt;
}

}  // namespace

std::optional<ConfigError> apply_toml(Config& cfg, const std::string& text, const std::string& source) {
    auto e = apply_keys(cfg, text, source);
    if (e) e->message = boards::one_line(e->message);  // it may quote a key or a value of the file
    return e;
}

namespace {

// The text of a config file, or its error.
std::optional<ConfigError> read_config_file(const std::string& path, std::string& text) {
    std::string err;
    if (!boards::read_text_file(path, text, err))
        return ConfigError{ConfigError::Kind::FileUnreadable, "cannot read config file " + path};
    return std::nullopt;
}

}  // namespace

std::optional<ConfigError> apply_toml_file(Config& cfg, const std::string& path) {
    std::string text;
    if (auto e = read_config_file(path, text)) return e;
    return apply_toml(cfg, text, path);
}

std::optional<ConfigError> load_config(Config& cfg, const std::vector<std::string>& files,
                                       const std::optional<std::string>& board_override) {
    std::vector<std::string> texts;
    std::string board = cfg.run.board;
    for (const auto& f : files) {
        if (auto e = read_config_file(f, texts.emplace_back())) return e;
        toml::table t;
        if (auto e = parse(texts.back(), f, t)) return e;
        if (auto* n = t["run"]["board"].node()) {
            if (!n->is_string())
                return ConfigError{ConfigError::Kind::WrongType, "'run.board' in " + f + " must be a string, not " +
                                                                     type_name(*n)};
            board = n->as_string()->get();
        }
    }
    if (board_override) board = *board_override;
    if (auto e = apply_board_defaults(cfg, board)) return e;
    for (std::size_t i = 0; i < files.size(); ++i)
        if (auto e = apply_toml(cfg, texts[i], files[i])) return e;
    cfg.run.board = board;
    return std::nullopt;
}

std::string tick_us_problem(int64_t tick_us) {
    if (tick_us == 0 || tick_us >= kMinTickUs) return "";
    return std::to_string(tick_us) + " is below the shortest tick of " + std::to_string(kMinTickUs) +
           " us that a tick's work fits in (0: one tick per control step)";
}

bool bus_takes_virtual_board(const std::string& bus) noexcept {
    return bus == "serial:pty" || bus.rfind("slcan:pty", 0) == 0;
}

namespace {

// The planner (DYNA) or evaluator (LLFQI) count against the algorithm's limits; SARSA plans not.
std::optional<std::string> planners_problem(const RunSettings& r) {
    if (r.planners < 0 || r.algo == Algo::Sarsa) return std::nullopt;  // -1: the default, clamped at run time
    const bool llfqi = r.algo == Algo::Llfqi;
    const int lo = llfqi ? kMinLlfqiEvaluators : 0, hi = llfqi ? kMaxLlfqiEvaluators : kMaxDynaPlanners;
    if (r.planners >= lo && r.planners <= hi) return std::nullopt;
    return "run.planners (--planners) = " + std::to_string(r.planners) + " is out of range for --algo " +
           to_string(r.algo) + ": [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

}  // namespace

std::optional<ConfigError> validate(const Config& cfg) {
    const auto bad = [](std::string m) { return ConfigError{ConfigError::Kind::BadValue, std::move(m)}; };
    for (int j = 0; j < kMaxJoints; ++j)
        if (!(cfg.limits.position_min[j] < cfg.limits.position_max[j]))
            return bad("limits.position_min[" + std::to_string(j) + "] must be below limits.position_max[" +
                       std::to_string(j) + "]");
    if (cfg.run.bus.empty()) return bad("run.bus is empty (loopback, vcan0, slcan:/dev/..., serial:/dev/...)");
    if (cfg.run.log_dir.empty()) return bad("run.log_dir is empty");
    if (auto m = planners_problem(cfg.run)) return bad(*m);
    if (cfg.run.virtual_board && !bus_takes_virtual_board(cfg.run.bus))
        return bad("run.virtual_board: --virtual-board needs --bus slcan:pty or serial:pty, not " +
                   boards::one_line(cfg.run.bus) +
                   (cfg.run.bus.rfind("loopback", 0) == 0 ? " (loopback always has its virtual board)"
                                                          : " (there the board is the rig itself)"));
    if (!cfg.run.summary_json.empty()) {
        const std::string m = output_file_problem(cfg.run.summary_json);
        if (!m.empty()) return bad("run.summary_json (--summary-json): " + m);
    }
    if (cfg.run.tick_us > 0 && cfg.run.control_step_s > 0) {
        const auto step_us = static_cast<long long>(std::llround(cfg.run.control_step_s * 1e6));
        if (step_us % cfg.run.tick_us != 0)
            return bad("run.tick_us = " + std::to_string(cfg.run.tick_us) + " does not divide the control step of " +
                       std::to_string(step_us) + " us");
    }
    return std::nullopt;
}

}  // namespace rtdyna::fw
