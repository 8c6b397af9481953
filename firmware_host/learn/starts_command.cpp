// `learn starts`: the start states a `learn run` batch draws for its trials (learning and test
// alternately, learner::TrialStarts), without running it, and for each test trial its distance
// to the nearest start of the learning trials before it: how well a run's experienced start
// states cover the ones it is tested from (docs/RESULTS.md, the two-link's plateau).
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "firmware_host/common/task_registry.hpp"
#include "firmware_host/learn/commands.hpp"
#include "learner/experiment.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::fw::learn {

namespace {

int bad(const std::string& msg) {
    std::fprintf(stderr, "learn starts: %s\n", msg.c_str());
    return 2;
}

// Euclidean in the task's units; a periodic dimension (an angle) the shorter way round.
double distance(const learner::Problem& p, const learner::StateVec& a, const learner::StateVec& b) {
    double sum = 0.0;
    for (int i = 0; i < p.state_dim; ++i) {
        const double d = p.periodic[i] ? learner::wrap_angle(a[i] - b[i]) : a[i] - b[i];
        sum += d * d;
    }
    return std::sqrt(sum);
}

}  // namespace

int starts_command(const StartsOptions& o) {
    const TaskEntry* t = find_task(o.task);
    if (!t) return bad("unknown task '" + o.task + "' (known: " + known_task_names() + ")");
    if (const std::string err = check_run_range(o.first_run, o.runs); !err.empty()) return bad(err);
    if (o.trials < 1 || o.trials > kMaxStartsTrials)
        return bad("--trials must be in [1, " + std::to_string(kMaxStartsTrials) + "] (got " +
                   std::to_string(o.trials) + ")");
    const learner::Problem& p = t->problem;
    std::printf("run,trial,kind");
    for (int i = 0; i < p.state_dim; ++i) std::printf(",s%d", i + 1);
    std::printf(",nearest_learning_start\n");
    std::vector<learner::StateVec> learned;
    learned.reserve(static_cast<std::size_t>(o.trials));
    for (int r = 0; r < o.runs; ++r) {
        const int index = o.first_run - 1 + r;  // as learn run numbers and seeds its runs
        learner::TrialStarts starts(*t->env, learner::run_seed(o.seed, index));
        learned.clear();
        for (int k = 1; k <= o.trials; ++k) {
            for (const bool test : {false, true}) {
                const learner::StateVec s = starts.next();
                std::printf("%d,%d,%s", index + 1, k, test ? "test" : "learn");
                for (int i = 0; i < p.state_dim; ++i) std::printf(",%.17g", s[i]);
                if (test) {
                    double nearest = std::numeric_limits<double>::infinity();
                    for (const auto& l : learned) nearest = std::fmin(nearest, distance(p, s, l));
                    std::printf(",%.17g\n", nearest);
                } else {
                    learned.push_back(s);
                    std::printf(",\n");
                }
            }
        }
    }
    return std::fflush(stdout) == 0 ? 0 : 1;
}

}  // namespace rtdyna::fw::learn
