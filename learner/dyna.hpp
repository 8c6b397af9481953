#pragma once
// Parallel DYNA (Algorithm 1, Section IV-B): a model of the plant learned from the control
// thread's transitions, and P planning threads that rehearse trajectories on it and write SARSA(0)
// updates into the same lock-free WeightTable as the agent.
//
//   control thread --push_transition / note_start_state (SPSC ring, never blocks)--> model thread
//   model thread: drains the ring into the TransitionStore, rebuilds the kd-tree off to the side
//                 about once per second of experience (sooner while small) and publishes it
//   planners x P: start at an experienced start state (or the current / a random experienced
//                 state), predict (s, a) -> (r, s') with the model, a' ~ ε-greedy(Q(s')),
//                 θ += (α/10) δ φ(s, a) (Eq. 8, no traces), until a predicted terminal (absorbing:
//                 no bootstrap), the trial length, or an unreliable prediction (predicted standard
//                 deviation of a state dimension above that dimension's range).
//
// Timing modes (Figure 6, Table II):
//   free       planners run freely on their cores (the real controller; learn --realtime)
//   lockstep   the agent grants exactly K planning steps per control step and waits for them;
//              the model is updated on the agent's thread between steps, so that P = 1 with a
//              fixed seed is deterministic (learn --lockstep K, --realtime-equivalent)
//   inline     single-threaded DYNA: model update and K planning steps inside the agent's step
// A planning step is one model prediction; a successful one is followed by one SARSA(0) update
// (an update). A failed or unreliable prediction ends the planning episode and still counts as
// a step of the budget, so a model that cannot predict never stalls the agent.
//
// Rebuild schedule: measured in experience (transitions × control step), not wall-clock time,
// so that it is the same in real time and in accelerated runs: a rebuild when one second of new
// experience has arrived, or when the new rows reach a quarter of the published ones (the first
// trees come after 1, 2, 3, 4, 5, 6, 7, 8, 10, ... rows). A fresher model does not learn faster:
// rebuilt at every control step, neither the cart-double-pole nor the two-link rose sooner
// (docs/RESULTS.md, "The model's rebuild period").
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "learner/dyna_options.hpp"
#include "learner/lwr_model.hpp"
#include "learner/sogp_model.hpp"
#include "learner/model.hpp"
#include "learner/problem.hpp"
#include "learner/q_function.hpp"
#include "learner/weight_table.hpp"
#include "rt/rng.hpp"
#include "rt/seqlock.hpp"
#include "rt/spsc_ring.hpp"

namespace rtdyna::learner {

struct DynaConfig {
    int planners = 1;                         // P planning threads (0 is allowed: model only)
    std::vector<int> cpus;                    // pin planner i to cpus[i % size] (empty: no pinning)
    PlanTiming timing = PlanTiming::free;
    Readout readout = Readout::stochastic;    // Table II: stochastic / deterministic LWR
    PlanStart start = PlanStart::experienced_start;
    bool known_reward = false;                // the task's reward and termination, not learned ones
    // A diagnostic between the two: the learned reward's predicted mean, not a draw from it
    // (Readout::mean_reward), while the next state and termination are read out as configured.
    // It separates what the learned reward costs by its bias from what it costs by its noise
    // (docs/RESULTS.md, the two-link).
    bool mean_reward = false;
    // With mean_reward: plan on the mean plus this many predicted σ (Eq. 19) of the reward, an
    // optimism that is largest where the fit is worst. A diagnostic, off the paper (RESULTS.md).
    double reward_sd_bonus = 0.0;
    // A diagnostic: every planned reward r (learned or known) becomes scale·r + offset. With the
    // known reward it gives an exact reward as flat, or as low, as the learned one; with the
    // learned one a positive offset undoes its low bias at the two-link's goal (docs/RESULTS.md).
    double reward_scale = 1.0, reward_offset = 0.0;
    bool perfect_model = false;               // the true plant as the model (needs an Environment)
    bool sogp_model = false;                  // the sparse online GP (Section III-E) instead of LWR
    double alpha_scale = 0.1;                 // planning α = α / 10 (Section VI)
    double epsilon = -1;                      // planning ε; < 0: the problem's ε
    // Test trials (DynaAgent): by default the planners stop while one runs. With this set they go
    // on (K per test step in lockstep), as rtdyna's free-running planners do on a rig; the paper
    // does not say which it did.
    bool plan_in_test_trials = false;
    TestTrialData test_trial_data = TestTrialData::none;  // what test trials feed the model
    // A diagnostic: false keeps the learning trials' transitions out of the model (their start
    // states still go in), so that with test_trial_data = all it learns from test trials alone:
    // about as many transitions as by default, but where the greedy policy goes. It separates
    // what test transitions give by their number from what they give by where they lie
    // (docs/RESULTS.md, "Test trials' transitions: their number or where they lie").
    bool learning_trial_transitions = true;
    // Steps after which a planning episode is cut (a time-out, bootstrapped). 0: the task's trial
    // length. Section IV-B bounds a trajectory only by σ; a cap is still needed, since a model can
    // stay reliable forever (a pendulum at rest).
    int episode_steps = 0;
    OutOfRange out_of_range = OutOfRange::plan_on;  // a diagnostic, off the paper (RESULTS.md)
    uint64_t seed = 1;                        // planner i draws from Rng(seed, i)
    double rebuild_every_s = 1.0;             // of experience (Algorithm 1: ModelThread at 1 Hz)
    LwrConfig lwr;
    SogpModelConfig sogp;
};

// Named setup errors (the constructor throws std::invalid_argument with this text).
std::string validate(const DynaConfig& cfg, const Problem& p, const Environment* env);

struct DynaStats {
    uint64_t planning_steps = 0;    // predictions attempted
    uint64_t planning_updates = 0;  // SARSA(0) updates made
    uint64_t episodes = 0;          // planning episodes started
    uint64_t terminals = 0;         // ended at a predicted terminal
    uint64_t unreliable = 0;        // ended on a prediction's standard deviation above the range
    uint64_t failed = 0;            // ended on a failed prediction (no model yet, too few points...)
    uint64_t timeouts = 0;          // ended at the trial length
    uint64_t out_of_range = 0;      // predictions outside a non-periodic dimension's range (kept)
    uint64_t model_size = 0;        // transitions stored
    uint64_t start_states = 0;      // experienced start states stored (planning starts)
    uint64_t model_published = 0;   // transitions the planners see
    uint64_t rebuilds = 0;          // kd-trees published
    uint64_t ring_drops = 0;        // pushes refused because the ring was full
    uint64_t store_drops = 0;       // transitions refused because the store was full
    // CPU time of the planning steps, summed over planners (each thread's own clock): with
    // lockstep timing, what the K asked for costs on this machine, whatever else shares it.
    double planning_cpu_s = 0.0;
};

class Planner;

// The agent's current state as planners see it (a nested struct with member initialisers is not
// yet default-constructible inside its class, which the Seqlock checks).
struct DynaCurrentState {
    StateVec s{};
    bool valid = false;
};

class Dyna {
public:
    // Setup. `table` is the agent's weight table (shared); `env` is needed for known_reward,
    // perfect_model and PlanStart::task_start (it must be stateless, see learner::Environment) and
    // may be null otherwise.
    Dyna(const Problem& p, WeightTable& table, const DynaConfig& cfg, const Environment* env = nullptr);
    ~Dyna();
    Dyna(const Dyna&) = delete;
    Dyna& operator=(const Dyna&) = delete;

    // --- Control thread, real-time safe: SPSC push, never blocks, no allocation, no syscall. ---
    bool push_transition(const Transition& t) noexcept;   // false: ring full (counted)
    bool note_start_state(const StateVec& s0) noexcept;   // an experienced start state
    void note_current_state(const StateVec& s) noexcept;  // for PlanStart::current_state
    // A trial's real experience through the two above: all of a learning trial's, of a test
    // trial's what config().test_trial_data lets in. Both feeds (DynaAgent, rtdyna's controller)
    // go through these, so that `learn` and rtdyna filter test trials alike.
    void offer_start_state(const StateVec& s0, bool test_trial) noexcept;
    void offer_transition(const Transition& t, bool test_trial) noexcept;

    // Setup/teardown (not real-time): threads for the model (free timing) and the planners.
    void start();
    void stop() noexcept;

    // Agent thread, once per control step (lockstep / inline timing only; no-op for free):
    // updates the model from the ring, then makes exactly k planning steps (lockstep: by the
    // planner threads, waiting for them; inline: on the calling thread). Not real-time.
    void control_step(uint64_t k) noexcept;

    // Pause/resume the planners (e.g. during test trials); free timing only.
    void set_paused(bool paused) noexcept { paused_.store(paused, std::memory_order_relaxed); }

    // Any thread.
    DynaStats stats() const noexcept;
    const DynaConfig& config() const noexcept { return cfg_; }
    const Problem& problem() const noexcept { return problem_; }
    Model& model() noexcept { return *model_; }

    // Checkpoint hooks. planner_rng_states(): any thread (setup code: allocates), one state per
    // planner thread, each from the start of its current planning episode. set_...: before
    // start(); false (nothing changed) unless there is exactly one state per planner.
    std::vector<rt::Rng::State> planner_rng_states() const;
    bool set_planner_rng_states(const std::vector<rt::Rng::State>& states) noexcept;
    // Checkpoint hook (call with the threads stopped): the raw transitions and start states.
    bool save_model(const std::string& path) const;
    bool load_model(const std::string& path);

    // Model side, for benchmarks and the model thread: drain the ring into the model and publish
    // when the rebuild schedule says so. Returns the records drained. The model thread's or (in
    // lockstep/inline timing) the agent thread's.
    std::size_t update_model() noexcept;

private:
    struct Record {
        Transition t;
        bool start_only = false;  // t.s is a start state, nothing else
    };
    static constexpr std::size_t kRingCapacity = 4096;

    void model_loop() noexcept;
    std::size_t drain_ring() noexcept;  // update_model's first half: the ring into the store
    void planner_loop(int i) noexcept;

    const Problem& problem_;
    DynaConfig cfg_;
    const Environment* env_;
    WeightTable& table_;
    std::unique_ptr<Model> model_;
    std::unique_ptr<rt::SpscRing<Record, kRingCapacity>> ring_;
    std::vector<std::unique_ptr<Planner>> planners_;
    std::unique_ptr<Planner> inline_planner_;
    std::vector<std::thread> threads_;
    std::thread model_thread_;
    std::atomic<bool> running_{false};
    std::atomic<bool> paused_{false};
    std::atomic<uint64_t> ring_drops_{0};
    // DynaStats::planning_cpu_s: planner threads add theirs on exit, the agent thread its
    // lockstep/inline planning.
    std::atomic<uint64_t> planning_cpu_ns_{0};
    // Rebuild schedule (model side only).
    std::size_t rows_at_publish_ = 0;
    std::size_t starts_at_publish_ = 0;
    // Lockstep budget: planners claim tickets below granted_; the agent waits for done_.
    std::atomic<uint64_t> granted_{0};
    std::atomic<uint64_t> claimed_{0};
    std::atomic<uint64_t> done_{0};
    // Wake-up generations: 32-bit, so that wait/notify are plain futex calls (libstdc++ waits on
    // 64-bit atomics through a shared proxy, which measured tens of ms per hand-over here).
    std::atomic<uint32_t> grant_gen_{0};
    std::atomic<uint32_t> done_gen_{0};
    // The agent's current state (PlanStart::current_state): a seqlock, no torn reads, no lock.
    rt::Seqlock<DynaCurrentState> current_;

    friend class Planner;
    bool read_current_state(StateVec& s) const noexcept;
};

}  // namespace rtdyna::learner
