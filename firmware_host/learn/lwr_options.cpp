#include "firmware_host/learn/lwr_options.hpp"

namespace rtdyna::fw::learn {

std::string set_lwr_options(const std::string& knn_distance, const std::string& reward_fit, learner::LwrConfig& c,
                            const std::string& knn_search) {
    if (knn_distance != "periodic" && knn_distance != "plain")
        return "--knn-distance must be 'periodic' or 'plain' (got '" + knn_distance + "')";
    if (reward_fit != "linear" && reward_fit != "quadratic")
        return "--reward-fit must be 'linear' or 'quadratic' (got '" + reward_fit + "')";
    if (knn_search != "automatic" && knn_search != "scan" && knn_search != "walk")
        return "--knn-search must be 'automatic', 'scan' or 'walk' (got '" + knn_search + "')";
    c.search = knn_search == "scan"   ? learner::KnnSearch::scan
               : knn_search == "walk" ? learner::KnnSearch::walk
                                      : learner::KnnSearch::automatic;
    c.periodic_distance = knn_distance == "periodic";
    c.reward_fit = reward_fit == "quadratic" ? learner::LwrConfig::RewardFit::quadratic : learner::LwrConfig::RewardFit::linear;
    return "";
}

}  // namespace rtdyna::fw::learn
