#pragma once
// The LWR model's choices as `learn` spells them, shared by run, model-error and bench-planning.
#include <string>

#include "learner/lwr_model.hpp"

namespace rtdyna::fw::learn {

// --knn-distance periodic|plain, --reward-fit linear|quadratic and --knn-search
// automatic|scan|walk into c. Returns "" on success, else the error (the caller adds its own
// prefix); c is left unchanged then.
std::string set_lwr_options(const std::string& knn_distance, const std::string& reward_fit, learner::LwrConfig& c,
                            const std::string& knn_search = "automatic");

}  // namespace rtdyna::fw::learn
