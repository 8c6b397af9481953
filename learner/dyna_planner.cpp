#include "learner/dyna_planner.hpp"

#include <stdexcept>

#include "learner/dyna.hpp"
#include "learner/experiment.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::learner {

Planner::Planner(const Problem& p, WeightTable& table, Model& model, const DynaConfig& cfg, const Environment* env,
                 const Dyna* owner, uint64_t seed)
    : p_(p),
      q_(p, table),
      reader_(model.make_reader()),
      env_(env),
      owner_(owner),
      readout_(cfg.known_reward  ? without_reward_and_termination_draws(cfg.readout)
               : cfg.mean_reward ? without_reward_draw(cfg.readout)
                                 : cfg.readout),
      start_(cfg.start),
      known_reward_(cfg.known_reward),
      mean_reward_(cfg.mean_reward),
      reward_sd_bonus_(cfg.reward_sd_bonus),
      reward_scale_(cfg.reward_scale),
      reward_offset_(cfg.reward_offset),
      alpha_(p.alpha * cfg.alpha_scale),
      epsilon_(cfg.epsilon >= 0 ? cfg.epsilon : p.epsilon),
      gamma_(p.gamma),
      episode_cap_(cfg.episode_steps > 0 ? cfg.episode_steps : steps_per_trial(p)),
      out_of_range_(cfg.out_of_range),
      rng_(seed) {
    rng_snapshot_.store(rng_.state());
    if (!reader_) throw std::invalid_argument("dyna: no model reader left (too many planners)");
    if (known_reward_ && !env_) throw std::invalid_argument("dyna: known reward needs the task's environment");
    if (start_ == PlanStart::task_start && !env_)
        throw std::invalid_argument("dyna: planning from the task's start distribution needs the task's environment");
}

bool Planner::begin() noexcept {
    rng_snapshot_.store(rng_.state());  // seqlock write: wait-free for this (the only) writer
    bool ok = false;
    switch (start_) {
        case PlanStart::experienced_start: ok = reader_->random_start_state(rng_, s_); break;
        case PlanStart::current_state:
            ok = owner_ && owner_->read_current_state(s_);
            if (!ok) ok = reader_->random_start_state(rng_, s_);
            break;
        case PlanStart::random_experienced: ok = reader_->random_state(rng_, s_); break;
        case PlanStart::task_start:
            s_ = env_->start(rng_);  // the constructor checked env_
            ok = true;
            break;
    }
    if (!ok) return false;
    double q[kMaxActions];
    Features f[kMaxActions];
    q_.values(s_, q, f);
    a_ = q_.epsilon_greedy(q, epsilon_, rng_);
    f_ = f[a_];
    ep_steps_ = 0;
    in_episode_ = true;
    PlannerCounters::bump(c_.episodes);
    return true;
}

bool Planner::step() noexcept {
    reader_->refresh();  // switch to the newest tree (hazard-pointer pin; never blocks)
    PlannerCounters::bump(c_.steps);
    if (!in_episode_ && !begin()) {
        last_status_ = PredictStatus::no_model;
        PlannerCounters::bump(c_.failed);
        return false;
    }
    // Algorithm 1 line 22: predict r, s' with the model.
    Prediction pr;
    const PredictStatus st = reader_->predict(s_, a_, readout_, rng_, pr);
    last_status_ = st;
    if (st != PredictStatus::ok) {
        in_episode_ = false;
        PlannerCounters::bump(c_.failed);
        return false;
    }
    // Line 26: an unreliable prediction (σ above a state dimension's range) ends the episode.
    for (int j = 0; j < p_.state_dim; ++j) {
        const double range = p_.state_hi[j] - p_.state_lo[j];
        if (!(pr.s_sd[j] <= range)) {
            in_episode_ = false;
            PlannerCounters::bump(c_.unreliable);
            return false;
        }
    }
    // By default counted, not acted on: the paper bounds a trajectory only by σ (above), and a
    // predicted state beyond a range (a velocity past the two-link's saturation, a cart past the
    // track) is still planned from. docs/RESULTS.md has what clamping, ending or terminating there did.
    bool outside = false;
    for (int j = 0; j < p_.state_dim; ++j)
        if (!p_.periodic[j] && !(pr.s_next[j] >= p_.state_lo[j] && pr.s_next[j] <= p_.state_hi[j])) {
            PlannerCounters::bump(c_.out_of_range);
            outside = true;
            break;
        }
    if (outside && out_of_range_ == OutOfRange::end_episode) {
        in_episode_ = false;
        return false;
    }
    if (mean_reward_) pr.r = pr.r_mean + reward_sd_bonus_ * pr.r_sd;
    if (known_reward_) {  // Table II "known reward function": true reward and termination
        pr.r = env_->reward(s_, a_, pr.s_next);
        pr.terminal = env_->terminal(pr.s_next);
    }
    if (outside && out_of_range_ == OutOfRange::terminal) pr.terminal = true;
    pr.r = reward_scale_ * pr.r + reward_offset_;
    const double q_sa = q_.value(f_);
    if (pr.terminal) {
        // A predicted terminal state is absorbing: no bootstrap, the episode ends.
        q_.update(f_, alpha_ * (pr.r - q_sa));
        PlannerCounters::bump(c_.updates);
        PlannerCounters::bump(c_.terminals);
        in_episode_ = false;
        return true;
    }
    // Lines 23-25: a' ~ ε-greedy(Q(s', ·)); SARSA(0) towards r + γ Q(s', a') (Eq. 8, α/10).
    double qn[kMaxActions];
    Features fn[kMaxActions];
    q_.values(pr.s_next, qn, fn);
    const int an = q_.epsilon_greedy(qn, epsilon_, rng_);
    q_.update(f_, alpha_ * (pr.r + gamma_ * qn[an] - q_sa));
    PlannerCounters::bump(c_.updates);
    s_ = pr.s_next;
    a_ = an;
    f_ = fn[an];
    if (++ep_steps_ >= episode_cap_) {  // a time-out (already bootstrapped)
        in_episode_ = false;
        PlannerCounters::bump(c_.timeouts);
    }
    return true;
}

}  // namespace rtdyna::learner
