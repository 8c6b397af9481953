#include "firmware_host/learn/lwr_options.hpp"

#include "firmware_host/learn/choice.hpp"

namespace rtdyna::fw::learn {

namespace {
constexpr Choice<bool> kKnnDistances[] = {{"periodic", true}, {"plain", false}};
constexpr Choice<learner::LwrConfig::RewardFit> kRewardFits[] = {{"linear", learner::LwrConfig::RewardFit::linear},
                                                                 {"quadratic", learner::LwrConfig::RewardFit::quadratic}};
constexpr Choice<learner::KnnSearch> kKnnSearches[] = {
    {"automatic", learner::KnnSearch::automatic}, {"scan", learner::KnnSearch::scan}, {"walk", learner::KnnSearch::walk}};
}  // namespace

std::string set_lwr_options(const std::string& knn_distance, const std::string& reward_fit, learner::LwrConfig& c,
                            const std::string& knn_search) {
    learner::LwrConfig out = c;
    if (std::string e = choose("--knn-distance", knn_distance, kKnnDistances, out.periodic_distance); !e.empty()) return e;
    if (std::string e = choose("--reward-fit", reward_fit, kRewardFits, out.reward_fit); !e.empty()) return e;
    if (std::string e = choose("--knn-search", knn_search, kKnnSearches, out.search); !e.empty()) return e;
    c = out;
    return "";
}

}  // namespace rtdyna::fw::learn
