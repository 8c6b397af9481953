#pragma once
// The choices that make Table II's DYNA variants, in a header of their own so that the planner
// (dyna_planner.hpp) can hold them without including all of dyna.hpp.
#include <cstdint>

namespace rtdyna::learner {

// task_start is a diagnostic, not the paper's: fresh draws from the task's start distribution
// (it needs the true system), to tell how much the end performance is limited by how few start
// states a short run has experienced (docs/RESULTS.md, the two-link).
enum class PlanStart : uint8_t { experienced_start, current_state, random_experienced, task_start };
enum class PlanTiming : uint8_t { free, lockstep, inline_ };
// A predicted state outside the model's ranges (a non-periodic coordinate; Section III-D chose
// the ranges "such that [they are] not exceeded during normal operation"): plan on from it (the
// default), end the planning episode without an update (what the authors' grl DynaAgent does
// with a prediction outside its observation range), or take it as a terminal state (the
// cart-double-pole's ranges of x and both angles, and the cart-pole's of x, are its failure bounds).
enum class OutOfRange : uint8_t { plan_on, end_episode, terminal };
// What of a test trial's experience goes to the model: nothing (the default: only learning time
// buys model data), its start state (one more experienced start for the planners), or its start
// state and transitions. The last two are diagnostics, off the paper's protocol as we read it
// (experience whose time is not counted): `all` speeds the two-link's and the cart-double-pole's
// rise, `starts` alone does not (docs/RESULTS.md).
enum class TestTrialData : uint8_t { none, start_states, all };

const char* to_string(PlanStart s) noexcept;
const char* to_string(PlanTiming t) noexcept;

}  // namespace rtdyna::learner
