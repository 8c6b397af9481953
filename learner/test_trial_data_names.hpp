#pragma once
// The names of TestTrialData's choices, listed once: `learn run --model-from-tests` and rtdyna's
// [learner] model_from_tests both read them.
#include "learner/dyna_options.hpp"

namespace rtdyna::learner {

struct TestTrialDataName {
    const char* name;
    TestTrialData value;
};
inline constexpr TestTrialDataName kTestTrialDataNames[] = {
    {"none", TestTrialData::none}, {"starts", TestTrialData::start_states}, {"all", TestTrialData::all}};

}  // namespace rtdyna::learner
