#pragma once
// How far a learned model's predictions are from the system it learned (Section III-D's LWR
// against the true plant), on the states a planner visits: trajectories from experienced start
// states under uniformly random actions, followed with the stochastic readout as Algorithm 1
// follows them, each query compared with the mean readout and with one step of the true system.
//
// Why the reward gets its own figures: Eq. 17 fits the reward linearly around the query, so a
// curved reward is biased by its curvature over the neighbourhood. Under a peaked reward the
// best states come out too low and the worst too high, a flattened reward landscape for the
// planner. The bias per quartile of the true reward shows it; the known-reward variant (Table
// II) removes it. The worst states' part comes from neighbourhoods that straddle a cusp at ±π,
// which plain distance (LwrConfig::periodic_distance = false) does not build.
//
// Setup-time code for a diagnostic program: allocates, never on a real-time thread.
#include <array>
#include <cstdint>

#include "learner/model.hpp"
#include "learner/problem.hpp"

namespace rtdyna::learner {

struct ModelErrorConfig {
    int queries = 20000;   // one-step comparisons
    int rollouts = 2000;   // open-loop comparisons of a predicted return
    int horizon = 20;      // steps per open-loop rollout
    uint64_t seed = 1;
};

struct ModelError {
    long queries = 0;   // one-step comparisons made
    long failed = 0;    // predictions that returned no result (a named PredictStatus)
    // Per state dimension, as fractions of the dimension's range (angles compared wrapped):
    StateVec rmse{};     // of the mean readout against the true next state
    StateVec sd_rms{};   // of the predicted standard deviation (Eq. 19)
    StateVec within_2sd{};  // fraction of errors within 2 predicted σ; 0.95 if σ were calibrated
    double reward_rmse = 0, reward_bias = 0;  // predicted minus true
    double reward_sd_rms = 0;  // of the reward's predicted σ: the stochastic readout's draw
    // By quartile of the true reward (0: the lowest rewards, 3: the highest).
    std::array<double, 4> quartile_bias{}, quartile_true_mean{};
    std::array<long, 4> quartile_count{};
    // Open-loop: the same random actions applied to the model (mean readout) and to the true
    // system from the same experienced start state, up to `horizon` steps or either's termination.
    long rollouts = 0;
    double return_rmse = 0;          // of the summed reward, predicted minus true
    double return_true_mean_abs = 0;
    StateVec final_rmse{};           // state error at the rollout's last step, fraction of range
};

// reader must see a published model. Never fails: a query whose prediction fails is counted in
// `failed` and its trajectory restarts.
ModelError measure_model_error(const Problem& p, const Environment& env, ModelReader& reader,
                               const ModelErrorConfig& cfg);

}  // namespace rtdyna::learner
