#include "firmware_host/learn/lwr_options.hpp"

namespace rtdyna::fw::learn {

std::string set_lwr_options(const std::string& knn_distance, const std::string& reward_fit, learner::LwrConfig& c) {
    if (knn_distance != "periodic" && knn_distance != "plain")
        return "--knn-distance must be 'periodic' or 'plain' (got '" + knn_distance + "')";
    if (reward_fit != "linear" && reward_fit != "quadratic")
        return "--reward-fit must be 'linear' or 'quadratic' (got '" + reward_fit + "')";
    c.periodic_distance = knn_distance == "periodic";
    c.reward_fit = reward_fit == "quadratic" ? learner::LwrConfig::RewardFit::quadratic : learner::LwrConfig::RewardFit::linear;
    return "";
}

}  // namespace rtdyna::fw::learn
