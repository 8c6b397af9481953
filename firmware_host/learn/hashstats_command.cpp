// `learn hashstats`: how often hashed tile coding makes two different tiles share one weight.
// Runs SARSA(lambda) on a task (learning and test trials, as `learn run` does), collects every
// (s, a) it updated, and counts the distinct tiles (64-bit keys, practically collision-free)
// against the distinct table slots they were masked to.
#include <algorithm>
#include <cstdio>
#include <string>
#include <unordered_map>
#include <vector>

#include "firmware_host/common/task_registry.hpp"
#include "firmware_host/learn/commands.hpp"
#include "learner/experiment.hpp"
#include "learner/sarsa_lambda.hpp"

namespace rtdyna::fw::learn {

namespace {
// Not the real-time path: a diagnostic that stores every learning transition.
class Collector final : public learner::ExperienceSink {
public:
    void on_start_state(const learner::StateVec&, bool) noexcept override {}
    void on_transition(const learner::Transition& t, bool test) noexcept override {
        if (!test) sa.emplace_back(t.s, t.a);
    }
    std::vector<std::pair<learner::StateVec, int>> sa;
};
}  // namespace

int hashstats_command(const HashStatsOptions& o) {
    const TaskEntry* t = find_task(o.task);
    if (!t) {
        std::fprintf(stderr, "learn hashstats: unknown task '%s'\n", o.task.c_str());
        return 2;
    }
    if (!(o.max_time_s > 0 && o.max_time_s <= kMaxSimulatedSeconds)) {
        std::fprintf(stderr, "learn hashstats: --max-time must be in (0, %g] seconds\n", kMaxSimulatedSeconds);
        return 2;
    }
    if (o.table_bits < 10 || o.table_bits > 30) {
        std::fprintf(stderr, "learn hashstats: --table-bits must be in [10, 30]\n");
        return 2;
    }
    const learner::Problem& p = t->problem;
    learner::SarsaAgent agent(p, std::size_t{1} << o.table_bits, learner::SarsaConfig::from(p));
    Collector col;
    agent.sarsa().set_experience_sink(&col);
    learner::ExperimentConfig cfg;
    cfg.max_time_s = o.max_time_s;
    cfg.seed = learner::run_seed(o.seed, 0);
    learner::run_experiment(p, *t->env, agent, cfg);

    std::vector<uint64_t> keys;
    keys.reserve(col.sa.size() * learner::kTilings);
    std::array<uint64_t, learner::kTilings> k{};
    for (const auto& [s, a] : col.sa) {
        agent.q().coder().keys(s, a, k);
        keys.insert(keys.end(), k.begin(), k.end());
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    std::printf("task %s, %g s simulated, %zu updates, table 2^%d = %zu weights\n", t->name, o.max_time_s,
                col.sa.size(), o.table_bits, std::size_t{1} << o.table_bits);
    for (int bits = std::max(10, o.table_bits - 4); bits <= std::min(30, o.table_bits + 4); ++bits) {
        const uint64_t mask = (uint64_t{1} << bits) - 1;
        std::unordered_map<uint64_t, int> per_slot;
        per_slot.reserve(keys.size() * 2);
        for (uint64_t key : keys) ++per_slot[key & mask];
        std::size_t shared = 0;
        for (const auto& [slot, n] : per_slot)
            if (n > 1) shared += static_cast<std::size_t>(n);
        std::printf("  2^%-2d: %zu distinct tiles written, load %.4f, %zu (%.3f %%) share a weight with another\n",
                    bits, keys.size(), double(keys.size()) / double(mask + 1), shared,
                    keys.empty() ? 0.0 : 100.0 * double(shared) / double(keys.size()));
    }
    return 0;
}

}  // namespace rtdyna::fw::learn
