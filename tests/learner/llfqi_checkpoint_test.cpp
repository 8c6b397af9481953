// LLFQI's checkpoint hooks: export of the samples with their targets, import into a fresh agent
// (which then answers from a rebuilt tree at once), and the refusals of import.
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "learner/llfqi.hpp"
#include "model_fixtures.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::learner;

namespace {
using testing::constant_cost_problem;

std::unique_ptr<LlfqiAgent> make(const Problem& p, std::size_t capacity = 4000) {
    LlfqiConfig cfg = testing::llfqi_test_config(LlfqiTiming::inline_, capacity);
    cfg.k_per_step = 200;
    std::string err;
    auto a = make_llfqi(p, cfg, &err);
    CHECK_TRUE_TEXT(a != nullptr, err.c_str());
    return a;
}

// The agent's samples and their targets, as a checkpoint takes them.
struct Exported {
    std::vector<Transition> t;
    std::vector<float> v;
};
Exported exported(const LlfqiAgent& agent) {
    Exported e;
    agent.export_samples(e.t, e.v);
    return e;
}

using testing::drive;
}  // namespace

TEST_GROUP(LlfqiCheckpoint){};

TEST(LlfqiCheckpoint, export_holds_every_sample_with_its_current_target) {
    const Problem p = constant_cost_problem();
    auto agent = make(p);
    drive(*agent, p, 600, 3);
    auto [t, v] = exported(*agent);
    LONGS_EQUAL(agent->samples(), t.size());
    LONGS_EQUAL(t.size(), v.size());
    CHECK(t.size() > 500);
    for (std::size_t j = 0; j < t.size(); ++j) {
        DOUBLES_EQUAL(agent->target_value(j), v[j], 0);
        DOUBLES_EQUAL(-1.0, t[j].r, 0);
    }
}

TEST(LlfqiCheckpoint, an_imported_agent_answers_from_the_saved_targets_before_any_update) {
    const Problem p = constant_cost_problem();
    auto first = make(p);
    drive(*first, p, 1500, 3);  // converged: Q = -10 everywhere
    auto [t, v] = exported(*first);

    auto second = make(p);
    std::string err;
    CHECK_TEXT(second->import_samples(t.data(), v.data(), t.size(), &err), err.c_str());
    LONGS_EQUAL(t.size(), second->samples());
    for (std::size_t j = 0; j < t.size(); ++j) DOUBLES_EQUAL(v[j], second->target_value(j), 0);
    // No evaluator update has run: the values come from the imported targets through the tree
    // and caches the import rebuilt (without the rebuild every estimate would be 0).
    LONGS_EQUAL(0, second->evaluator_updates());
    for (double x : {-0.8, 0.0, 0.9}) {
        double q[3];
        second->action_values(StateVec{x}, q);
        for (double qa : q) DOUBLES_EQUAL(-10.0, qa, 0.05);
    }
    // And it keeps learning from there: new samples append after the imported ones.
    drive(*second, p, 100, 4);
    CHECK(second->samples() > t.size());
    const std::vector<Transition> t2 = exported(*second).t;
    for (std::size_t j = 0; j < t.size(); ++j) CHECK(t2[j].s == t[j].s);
}

TEST(LlfqiCheckpoint, import_refuses_a_used_agent_too_many_samples_and_a_non_finite_target) {
    const Problem p = constant_cost_problem();
    auto used = make(p);
    drive(*used, p, 60, 3);
    auto [t, v] = exported(*used);
    std::string err;
    CHECK_FALSE(used->import_samples(t.data(), v.data(), t.size(), &err));
    CHECK(err.find("fresh") != std::string::npos);

    auto small = make(p, 10);
    err.clear();
    CHECK_FALSE(small->import_samples(t.data(), v.data(), t.size(), &err));
    CHECK(err.find("capacity") != std::string::npos);
    LONGS_EQUAL(0, small->samples());

    auto fresh = make(p);
    v[5] = std::numeric_limits<float>::quiet_NaN();
    err.clear();
    CHECK_FALSE(fresh->import_samples(t.data(), v.data(), t.size(), &err));
    CHECK(err.find("non-finite") != std::string::npos);
    LONGS_EQUAL(0, fresh->samples());
}
