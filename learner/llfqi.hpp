#pragma once
// Parallel locally linear fitted Q-iteration (Algorithm 3, Section IV-C): the paper's batch-style
// comparison. Q is not a weight table but the target values of the experienced samples,
// interpolated by locally weighted linear regression in value space:
//
//   agent:      on each real step computes Q̂(s', a') for every action by LWR over the stored
//               samples' targets, stores (s, a, r, s') with target r + γ Σ_a' π(s', a') Q̂(s', a')
//               (the expected on-policy update), and acts ε-greedily (Eq. 2) on the same Q̂.
//   evaluators: P threads pick a random stored sample and refresh its target the same way;
//               each update writes one atomic value.
//
// Caching (Eqs. 22-23): with z_i the neighbour inputs relative to the query and A = W [z, 1], the
// LWR estimate at the query is the intercept of X = (AᵀA)⁻¹ Aᵀ B with B = W v, i.e. a fixed linear
// combination Σ_i g_i v_i of the neighbours' values, g = w ⊙ (A (AᵀA)⁻¹ e_intercept). The k
// neighbours and g of every (sample, next action) depend only on positions, so they are computed
// when the sample is added and again only when a new kd-tree is built; an evaluator's update is
// |A| k multiply-adds and no allocation.
//
// Rebuilds (a new tree over every sample, every cache refitted; they allocate and grow with the
// sample count):
//   lockstep / inline: in the agent's tick(), in place, while no evaluator holds a ticket.
//   free (real time):  on a rebuild thread started by start(), into a second cache buffer and a
//                      second tree, then published with one atomic store; the agent and the
//                      evaluators switch at their next read-side section without ever waiting, and
//                      the rebuilder reuses the old pair only after every reader has left it
//                      (quiescent states; see Llfqi::rebuild_loop()). Samples the agent appends
//                      meanwhile are written into both buffers, so none is lost. The agent's
//                      begin_episode/step/tick then allocate nothing and never block.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "learner/agent.hpp"
#include "learner/problem.hpp"

namespace rtdyna::learner {

enum class LlfqiTiming : uint8_t {
    lockstep,  // the agent grants exactly K evaluator updates per control step and waits for them
    inline_,   // single-threaded: K updates inside the agent's tick
    free,      // evaluators and a rebuild thread run freely (real-time use; tick() does nothing)
};

struct LlfqiConfig {
    // A bound on P, not a slot count (the epochs are allocated for P): each evaluator is a thread
    // pinned to a core, and more threads than any machine here has cores only contend.
    static constexpr int kMaxEvaluators = 64;
    int evaluators = 1;          // P, 1 to kMaxEvaluators
    std::vector<int> cpus;       // pin evaluator i to cpus[i % size]
    LlfqiTiming timing = LlfqiTiming::lockstep;
    uint64_t k_per_step = 0;     // lockstep / inline: evaluator updates per control step
    std::size_t capacity = 50000;  // samples, preallocated (with their caches)
    float knn_eps = 0.5f;        // approximate kNN (as the LWR model)
    double ridge = 1e-6;         // Tikhonov, relative to diag(AᵀA)
    // Rebuild when the new samples reach rebuild_every_s of experience AND rebuild_fraction of
    // the tree (a rebuild recomputes every cache: its cost grows with the sample count).
    double rebuild_every_s = 1.0;
    double rebuild_fraction = 0.05;
    // Tests only: free timing's rebuild thread sleeps this long between refitting the caches and
    // publishing them, widening the window in which the agent appends during a rebuild.
    uint32_t publish_delay_us = 0;
    uint64_t seed = 1;
};

class LlfqiAgent : public Agent {
public:
    // Q̂(s, a) for every action by LWR over the current targets (the agent's own readout).
    // Agent thread only; allocation-free.
    virtual void action_values(const StateVec& s, double* q) noexcept = 0;
    virtual std::size_t samples() const noexcept = 0;
    // Evaluator updates so far (stats().planning_updates). Any thread: relaxed atomic loads only,
    // unlike stats(), whose episode counters belong to the agent's thread.
    virtual uint64_t evaluator_updates() const noexcept = 0;
    // The current target of sample j < samples() (tests, diagnostics). Any thread: one relaxed load.
    virtual double target_value(std::size_t j) const noexcept = 0;

    // Checkpointing: LLFQI's learned state is its samples with their targets; the reward range
    // that clamps targets is the range of the samples' rewards, and the kNN caches and the tree
    // are derived from the samples, so neither needs saving.
    //
    // Replaces `transitions` and `targets` with the published samples (rows whose caches and
    // target are in place, in order) and their current targets. Setup code (allocates): the main
    // thread, also while the agent and its threads run; it reads only rows below the published
    // count (immutable once appended) and loads targets relaxed, so a concurrent evaluator may be
    // one refresh ahead of what is saved, never half written.
    virtual void export_samples(std::vector<Transition>& transitions, std::vector<float>& targets) const = 0;
    // Appends n samples with their targets, then rebuilds tree and caches once inline so that
    // the agent continues exactly as after a rebuild. Before start() only, and on a fresh agent
    // (no samples yet). Allocates. Returns false with `error` set for a non-empty or started
    // agent, more samples than the capacity, an invalid sample or a non-finite target; the agent
    // may then hold part of the samples and is to be discarded.
    virtual bool import_samples(const Transition* transitions, const float* targets, std::size_t n,
                                std::string* error = nullptr) = 0;
};

// nullptr with `error` set for an unsupported shape or a bad config.
std::unique_ptr<LlfqiAgent> make_llfqi(const Problem& p, const LlfqiConfig& cfg, std::string* error = nullptr);

}  // namespace rtdyna::learner
