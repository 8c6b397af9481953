// `--algo sarsa`: SARSA(lambda) with Table I's parameters (Section IV), the paper's baseline.
#include <memory>

#include "firmware_host/learn/algo_registry.hpp"
#include "learner/sarsa_lambda.hpp"

namespace rtdyna::fw::learn {
namespace {

const bool registered = register_algo({
    "sarsa",
    "SARSA(lambda), replacing traces truncated below 1e-4, epsilon-greedy (Table I)",
    {},
    {},
    [](const RunContext& ctx) -> std::unique_ptr<learner::Agent> {
        return std::make_unique<learner::SarsaAgent>(ctx.problem, ctx.table_size,
                                                     learner::SarsaConfig::from(ctx.problem), ctx.seed);
    },
    true,
    {},
});

}  // namespace
}  // namespace rtdyna::fw::learn
