// `learn rollout`: the plant's trajectory under given action indices, at full double precision,
// so that anyone can check our physics against the paper's (or another implementation's).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "firmware_host/common/task_registry.hpp"
#include "firmware_host/learn/commands.hpp"

namespace rtdyna::fw::learn {

namespace {
int bad(const std::string& msg) {
    std::fprintf(stderr, "learn rollout: %s\n", msg.c_str());
    return 2;
}

template <class T, class Conv>
bool parse_list(const std::string& text, std::vector<T>& out, std::string& err, Conv conv) {
    out.clear();
    if (text.empty()) {
        err = "empty list";
        return false;
    }
    std::size_t pos = 0;
    while (true) {
        const std::size_t comma = text.find(',', pos);
        const std::string item = text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
        T v{};
        if (!conv(item, v)) {
            err = "'" + item + "' (item " + std::to_string(out.size() + 1) + ") is not a valid number";
            return false;
        }
        out.push_back(v);
        if (comma == std::string::npos) return true;
        pos = comma + 1;
    }
}
}  // namespace

bool parse_doubles(const std::string& text, std::vector<double>& out, std::string& err) {
    return parse_list(text, out, err, [](const std::string& s, double& v) {
        if (s.empty()) return false;
        char* end = nullptr;
        errno = 0;
        v = std::strtod(s.c_str(), &end);
        return errno == 0 && end && *end == '\0' && std::isfinite(v);
    });
}

bool parse_ints(const std::string& text, std::vector<long>& out, std::string& err) {
    return parse_list(text, out, err, [](const std::string& s, long& v) {
        if (s.empty()) return false;
        char* end = nullptr;
        errno = 0;
        v = std::strtol(s.c_str(), &end, 10);
        return errno == 0 && end && *end == '\0';
    });
}

int rollout_command(const RolloutOptions& o) {
    const TaskEntry* t = find_task(o.task);
    if (!t) return bad("unknown task '" + o.task + "' (known: " + known_task_names() + ")");
    const learner::Problem& p = t->problem;
    std::vector<double> s;
    std::vector<long> acts;
    std::string err;
    if (!parse_doubles(o.state, s, err)) return bad("--state: " + err);
    if (static_cast<int>(s.size()) != p.state_dim)
        return bad("--state has " + std::to_string(s.size()) + " values, task '" + o.task + "' needs " +
                   std::to_string(p.state_dim));
    if (!parse_ints(o.actions, acts, err)) return bad("--actions: " + err);
    for (std::size_t i = 0; i < acts.size(); ++i)
        if (acts[i] < 0 || acts[i] >= p.action_count)
            return bad("--actions item " + std::to_string(i + 1) + " is " + std::to_string(acts[i]) +
                       ", outside [0, " + std::to_string(p.action_count - 1) + "]");
    if (t->task) {
        const boards::TaskError e = t->task->check_state(s.data(), static_cast<int>(s.size()));
        if (e != boards::TaskError::ok) return bad(std::string("--state rejected: ") + boards::to_string(e));
    }

    learner::StateVec x{};
    for (int i = 0; i < p.state_dim; ++i) x[static_cast<std::size_t>(i)] = s[static_cast<std::size_t>(i)];
    auto print = [&](double time, const learner::StateVec& st, double r, bool terminal) {
        std::printf("%.17g", time);
        for (int i = 0; i < p.state_dim; ++i) std::printf(",%.17g", st[static_cast<std::size_t>(i)]);
        std::printf(",%.17g,%d\n", r, terminal ? 1 : 0);
    };
    print(0.0, x, 0.0, t->env->terminal(x));
    for (std::size_t k = 0; k < acts.size(); ++k) {
        const learner::Environment::Step st = t->env->step(x, static_cast<int>(acts[k]));
        x = st.s_next;
        print(static_cast<double>(k + 1) * p.control_step_s, x, st.r, st.terminal);
        if (st.terminal) {
            if (k + 1 < acts.size())
                std::fprintf(stderr, "learn rollout: terminal state after step %zu; %zu actions not applied\n",
                             k + 1, acts.size() - k - 1);
            break;
        }
    }
    return 0;
}

}  // namespace rtdyna::fw::learn
