#include "firmware_host/common/task_registry.hpp"

#include <array>

#include "boards/cartdoublepole/task.hpp"
#include "boards/cartpole/task.hpp"
#include "boards/pendulum/task.hpp"
#include "boards/twolink/task.hpp"

namespace rtdyna::fw {

static_assert(learner::kMaxStateDim == boards::kMaxPlantState, "state bounds must agree");
static_assert(learner::kMaxActionDim == boards::kMaxPlantInput, "input bounds must agree");
static_assert(learner::kMaxActions == boards::kMaxTaskActions, "action-set bounds must agree");

namespace {

// StateVec and TaskState are both std::array<double, 6>: the conversion is a copy.
boards::TaskState to_board(const learner::StateVec& s) noexcept {
    boards::TaskState t{};
    for (int i = 0; i < learner::kMaxStateDim; ++i) t[i] = s[i];
    return t;
}
learner::StateVec to_learner(const boards::TaskState& s) noexcept {
    learner::StateVec t{};
    for (int i = 0; i < learner::kMaxStateDim; ++i) t[i] = s[i];
    return t;
}

// Order: the four simulated tasks of Section V-A, the real-world variants of V-B, then
// variants that test a reading of the paper (docs/plants.md).
constexpr std::size_t kTaskCount = 7;

struct Registry {
    boards::pendulum::SwingUpTask pendulum{"pendulum"};
    boards::twolink::BalanceTask twolink{};
    boards::cartdoublepole::BalanceTask cartdoublepole{};
    boards::cartpole::SwingUpTask cartpole{};
    boards::pendulum::SwingUpTask pendulum_real{"pendulum-real"};
    boards::twolink::PickPlaceTask pickplace{};
    boards::twolink::BalanceTask twolink_grl{
        {.name = "twolink-grl",
         .summary = "two-link manipulator (V-A2), the reward's angles weighted 1 as in the authors' grl code",
         .angle_weight = 1.0}};
    std::array<TaskEnvironment, kTaskCount> envs{TaskEnvironment{pendulum},       TaskEnvironment{twolink},
                                                 TaskEnvironment{cartdoublepole}, TaskEnvironment{cartpole},
                                                 TaskEnvironment{pendulum_real},  TaskEnvironment{pickplace},
                                                 TaskEnvironment{twolink_grl}};
    std::array<TaskEntry, kTaskCount> entries{};

    Registry() noexcept {
        for (std::size_t i = 0; i < kTaskCount; ++i) {
            const boards::Task& t = envs[i].task();
            const boards::TaskSpec& sp = t.spec();
            entries[i] = TaskEntry{sp.name, sp.summary, make_problem(sp), &envs[i], &t.plant(), &t};
        }
    }
};

const Registry& registry() noexcept {
    static const Registry r;
    return r;
}

}  // namespace

learner::Problem make_problem(const boards::TaskSpec& sp) noexcept {
    learner::Problem p;
    p.name = sp.name;
    p.state_dim = sp.state_dim;
    p.action_dim = sp.action_dim;
    p.action_count = sp.action_count;
    for (int a = 0; a < learner::kMaxActions; ++a)
        for (int j = 0; j < learner::kMaxActionDim; ++j) p.actions[a][j] = sp.actions[a][j];
    for (int i = 0; i < learner::kMaxStateDim; ++i) {
        p.state_lo[i] = sp.state_lo[i];
        p.state_hi[i] = sp.state_hi[i];
        p.periodic[i] = sp.periodic[i];
        p.tile_width[i] = sp.tile_width[i];
    }
    for (int j = 0; j < learner::kMaxActionDim; ++j) {
        p.action_lo[j] = sp.action_lo[j];
        p.action_hi[j] = sp.action_hi[j];
    }
    p.gamma = sp.gamma;
    p.lambda = sp.lambda;
    p.alpha = sp.alpha;
    p.epsilon = sp.epsilon;
    p.q_init = sp.q_init;
    p.q_init_spread = sp.q_init_spread;
    p.control_step_s = sp.control_step_s;
    p.trial_s = sp.trial_s;
    return p;
}

const TaskEntry* find_task(std::string_view name) noexcept {
    for (const TaskEntry& e : registry().entries)
        if (name == e.name) return &e;
    return nullptr;
}

const TaskEntry* task_for_board(std::string_view board) noexcept {
    return find_task(board == "twolink" ? std::string_view("twolink-pickplace") : board);
}

std::span<const TaskEntry> all_tasks() noexcept { return registry().entries; }

// Any thread (the learner's control or planning threads).
learner::StateVec TaskEnvironment::start(rt::Rng& rng) const noexcept { return to_learner(task_->start(rng)); }

learner::Environment::Step TaskEnvironment::step(const learner::StateVec& s, int a) const noexcept {
    const boards::TaskStep t = task_->step(to_board(s), a);
    Step out;
    out.s_next = to_learner(t.s_next);
    out.r = t.r;
    out.terminal = t.terminal;
    return out;
}

double TaskEnvironment::reward(const learner::StateVec& s, int a, const learner::StateVec& s_next) const noexcept {
    return task_->reward(to_board(s), a, to_board(s_next));
}

bool TaskEnvironment::terminal(const learner::StateVec& s_next) const noexcept {
    return task_->terminal(to_board(s_next));
}

}  // namespace rtdyna::fw
