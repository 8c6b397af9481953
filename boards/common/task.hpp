#pragma once
// What a task adds to a plant (Section V): the discrete action set, control step, trial length,
// start distribution, reward, termination, normalising ranges and Table I's learning parameters.
// Plain types only: boards/ knows nothing of the learner; firmware_host/common/task_registry
// adapts a Task to learner::Problem / learner::Environment.
//
// Termination semantics (exact): terminal(s') == true means s' is absorbing: the learner must not
// bootstrap from it. Reaching trial_s is a time-out, NOT a terminal state.
// A Task is immutable after construction; every method is const and thread-safe.
#include <array>

#include "boards/common/dims.hpp"
#include "boards/common/plant.hpp"
#include "rt/rng.hpp"

namespace rtdyna::boards {

using TaskState = std::array<double, kMaxPlantState>;
using TaskAction = std::array<double, kMaxPlantInput>;  // physical input values (V, Nm or N)

struct TaskSpec {
    const char* name = "";
    const char* summary = "";
    int state_dim = 0;
    int action_dim = 0;
    int action_count = 0;
    // Physical value of each action index, in the order the paper lists the values
    // (two-link: index = 3 * i1 + i2).
    std::array<TaskAction, kMaxTaskActions> actions{};
    // Ranges used to normalise each dimension (Section III-D). For velocities: a range not
    // exceeded in normal operation (documented per task, measured; see docs/plants.md).
    TaskState state_lo{}, state_hi{};
    // Dimensions the learner should treat as periodic over [state_lo, state_hi) = [-pi, pi).
    // An angle that the task terminates long before it can wrap is not periodic for the learner.
    std::array<bool, kMaxPlantState> periodic{};
    TaskAction action_lo{}, action_hi{};
    TaskState tile_width{};  // Table I
    double gamma = 0, lambda = 0, alpha = 0, epsilon = 0;  // Table I
    // Initial Q(s,a) for every state and action: q_init plus the mean of the tilings' uniform
    // draws from [0, q_init_spread). The paper prints no initial value; 0 unless a task says why.
    double q_init = 0, q_init_spread = 0;
    double control_step_s = 0;
    double trial_s = 0;  // time-out, not terminal
    double terminal_penalty = 0;  // the reward of a failure transition (informational)
};

enum class TaskError {
    ok = 0,
    bad_action,      // action index outside [0, action_count)
    bad_state_size,  // state length != state_dim
    non_finite,      // a NaN or infinite state component
};
const char* to_string(TaskError e) noexcept;

struct TaskStep {
    TaskState s_next{};
    double r = 0.0;
    bool terminal = false;
    TaskError error = TaskError::ok;  // not ok: s_next = s, r = 0, terminal = true (stop the trial)
};

class Task {
public:
    virtual ~Task() = default;
    virtual const TaskSpec& spec() const noexcept = 0;
    virtual const Plant& plant() const noexcept = 0;

    // A start state of the task's distribution (Section V), drawn from rng (the caller's, per thread).
    virtual TaskState start(rt::Rng& rng) const noexcept = 0;
    // The reward of (s, a) -> s_next (the task's known reward function).
    virtual double reward(const TaskState& s, int a, const TaskState& s_next) const noexcept = 0;
    // True when s_next is absorbing (failure or goal reached).
    virtual bool terminal(const TaskState& s_next) const noexcept = 0;

    // One control step: the action's physical input held for control_step_s on the plant, then
    // reward and termination. Any thread; no allocation.
    TaskStep step(const TaskState& s, int a) const noexcept;

    // Checks a caller-given state (CLI rollout, a board's reading) before it is used.
    TaskError check_state(const double* s, int n) const noexcept;
};

}  // namespace rtdyna::boards
