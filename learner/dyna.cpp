#include "learner/dyna.hpp"

#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "learner/dyna_planner.hpp"
#include "learner/perfect_model.hpp"
#include "rt/periodic_loop.hpp"

namespace rtdyna::learner {

const char* to_string(PlanStart s) noexcept {
    switch (s) {
        case PlanStart::experienced_start: return "experienced";
        case PlanStart::current_state: return "current";
        case PlanStart::random_experienced: return "random";
        case PlanStart::task_start: return "task";
    }
    return "?";
}

const char* to_string(PlanTiming t) noexcept {
    switch (t) {
        case PlanTiming::free: return "free";
        case PlanTiming::lockstep: return "lockstep";
        case PlanTiming::inline_: return "inline";
    }
    return "?";
}

std::string validate(const DynaConfig& cfg, const Problem& p, const Environment* env) {
    if (p.state_dim <= 0 || p.state_dim > kMaxStateDim) return "dyna: problem has no valid state dimension";
    if (cfg.planners < 0 || cfg.planners > LwrConfig::kMaxReaders - 1)
        return "dyna: planners must be in [0, " + std::to_string(LwrConfig::kMaxReaders - 1) + "]";
    if (cfg.timing == PlanTiming::inline_ && cfg.planners != 0)
        return "dyna: single-threaded (inline) DYNA runs no planning threads (planners must be 0)";
    if (!(cfg.alpha_scale >= 0)) return "dyna: alpha scale must be >= 0";
    if (cfg.epsilon > 1) return "dyna: planning epsilon must be <= 1";
    if ((cfg.known_reward || cfg.perfect_model) && !env)
        return "dyna: known reward and perfect model need the task's environment";
    if (cfg.start == PlanStart::task_start && !env)
        return "dyna: planning from the task's start distribution needs the task's environment";
    if (cfg.perfect_model && cfg.sogp_model) return "dyna: choose one model: perfect or SOGP";
    if (cfg.mean_reward && (cfg.known_reward || cfg.perfect_model))
        return "dyna: the learned reward's mean needs a learned reward (not known reward or perfect model)";
    if (!std::isfinite(cfg.reward_scale) || !std::isfinite(cfg.reward_offset))
        return "dyna: reward scale and offset must be finite";
    if (!std::isfinite(cfg.reward_sd_bonus)) return "dyna: the reward's sd bonus must be finite";
    if (cfg.reward_sd_bonus != 0 && !cfg.mean_reward)
        return "dyna: the reward's sd bonus replaces the draw: it needs the mean reward";
    if (cfg.episode_steps < 0) return "dyna: planning episode steps must be >= 0 (0: the trial length)";
    if (!cfg.learning_trial_transitions && cfg.test_trial_data != TestTrialData::all)
        return "dyna: without the learning trials' transitions the model learns only from test trials' "
               "(test trial data must be all)";
    if (!(cfg.rebuild_every_s > 0)) return "dyna: rebuild period must be > 0";
    if (cfg.lwr.capacity == 0) return "dyna: model capacity must be > 0";
    for (int c : cfg.cpus)
        if (c < 0 || c >= CPU_SETSIZE) return "dyna: cpu index out of range";
    return {};
}

Dyna::Dyna(const Problem& p, WeightTable& table, const DynaConfig& cfg, const Environment* env)
    : problem_(p), cfg_(cfg), env_(env), table_(table), ring_(std::make_unique<rt::SpscRing<Record, kRingCapacity>>()) {
    const std::string err = validate(cfg, p, env);
    if (!err.empty()) throw std::invalid_argument(err);
    if (cfg.perfect_model) {
        model_ = std::make_unique<PerfectModel>(p, *env, cfg.lwr.capacity);
    } else if (cfg.sogp_model) {
        SogpModelConfig sc = cfg.sogp;
        sc.capacity = cfg.lwr.capacity;
        model_ = std::make_unique<SogpModel>(p, sc);
    } else {
        std::string why;
        model_ = make_lwr_model(p, cfg.lwr, &why);
        if (!model_) throw std::invalid_argument("dyna: " + why);
    }
    // Planner i draws from its own generator: a seed reproduces a lockstep run with P = 1.
    for (int i = 0; i < cfg.planners; ++i)
        planners_.push_back(std::make_unique<Planner>(p, table, *model_, cfg_, env, this,
                                                      cfg.seed * 0x9E3779B97F4A7C15ull + 17 * (i + 1)));
    if (cfg.timing == PlanTiming::inline_)
        inline_planner_ = std::make_unique<Planner>(p, table, *model_, cfg_, env, this, cfg.seed * 0x9E3779B97F4A7C15ull + 17);
}

Dyna::~Dyna() { stop(); }

std::vector<rt::Rng::State> Dyna::planner_rng_states() const {
    std::vector<rt::Rng::State> out;
    out.reserve(planners_.size());
    for (const auto& pl : planners_) out.push_back(pl->rng_snapshot());
    return out;
}

bool Dyna::set_planner_rng_states(const std::vector<rt::Rng::State>& states) noexcept {
    if (states.size() != planners_.size() || running_.load()) return false;
    for (std::size_t i = 0; i < states.size(); ++i) planners_[i]->set_rng_state(states[i]);
    return true;
}

// --- control thread ---

bool Dyna::push_transition(const Transition& t) noexcept {
    Record r;
    r.t = t;
    r.start_only = false;
    if (ring_->try_push(r)) return true;
    ring_drops_.store(ring_drops_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);  // one writer
    return false;
}

bool Dyna::note_start_state(const StateVec& s0) noexcept {
    Record r;
    r.t.s = s0;
    r.start_only = true;
    if (ring_->try_push(r)) return true;
    ring_drops_.store(ring_drops_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return false;
}

void Dyna::note_current_state(const StateVec& s) noexcept { current_.store(DynaCurrentState{s, true}); }

void Dyna::offer_start_state(const StateVec& s0, bool test_trial) noexcept {
    if (!test_trial || cfg_.test_trial_data != TestTrialData::none) note_start_state(s0);
}

void Dyna::offer_transition(const Transition& t, bool test_trial) noexcept {
    if (test_trial ? cfg_.test_trial_data == TestTrialData::all : cfg_.learning_trial_transitions) push_transition(t);
}

bool Dyna::read_current_state(StateVec& s) const noexcept {
    DynaCurrentState c;
    if (!current_.try_load(c) || !c.valid) return false;
    s = c.s;
    return true;
}

// --- model side ---

std::size_t Dyna::drain_ring() noexcept {
    std::size_t drained = 0;
    Record r;
    while (ring_->try_pop(r)) {
        if (r.start_only) model_->add_start_state(r.t.s);
        else model_->add(r.t);
        ++drained;
    }
    return drained;
}

std::size_t Dyna::update_model() noexcept {
    const std::size_t drained = drain_ring();
    const std::size_t rows = model_->size();
    const std::size_t fresh = rows - rows_at_publish_;
    // Rebuild schedule (see dyna.hpp): one second of new experience, or a quarter more rows.
    const bool due_time = static_cast<double>(fresh) * problem_.control_step_s >= cfg_.rebuild_every_s;
    const bool due_growth = fresh > 0 && fresh * 4 >= rows_at_publish_;
    if (fresh > 0 && (due_time || due_growth)) {
        try {
            model_->publish();  // builds the tree off to the side, then swaps (LwrModel)
        } catch (...) {
            // Out of memory while building: keep planning on the previous tree, try again later.
            return drained;
        }
        rows_at_publish_ = rows;
    }
    return drained;
}

void Dyna::model_loop() noexcept {
    // The model thread of Algorithm 1 (lines 13-18). It polls: the control thread must not make
    // the system call a wake-up would need.
    while (running_.load(std::memory_order_acquire)) {
        if (update_model() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    // What the control side pushed before stop() still reaches the store, so that a checkpoint
    // written after stop() holds every transition; no planner will plan on it.
    drain_ring();
}

// --- planners ---

namespace {
void pin_to(int cpu) noexcept {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);  // best effort
}
}  // namespace

void Dyna::planner_loop(int i) noexcept {
    if (!cfg_.cpus.empty()) pin_to(cfg_.cpus[static_cast<std::size_t>(i) % cfg_.cpus.size()]);
    Planner& pl = *planners_[static_cast<std::size_t>(i)];
    // The thread's planning CPU into planning_cpu_ns_, on every way out. A system call on entry
    // and exit only.
    struct CpuTally {
        std::atomic<uint64_t>& sum;
        int64_t t0 = rt::thread_cpu_ns();
        ~CpuTally() { sum.fetch_add(static_cast<uint64_t>(rt::thread_cpu_ns() - t0), std::memory_order_relaxed); }
    } tally{planning_cpu_ns_};
    if (cfg_.timing == PlanTiming::free) {
        int idle = 0;
        while (running_.load(std::memory_order_relaxed)) {
            if (paused_.load(std::memory_order_relaxed)) {
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
                continue;
            }
            if (pl.step()) {
                idle = 0;
            } else if (pl.last_status() == PredictStatus::no_model ||
                       pl.last_status() == PredictStatus::too_few_neighbours) {
                // Nothing to plan on yet: do not burn the core the control thread may need.
                if (++idle > 64) std::this_thread::sleep_for(std::chrono::milliseconds(1));
            }
        }
        return;
    }
    // Lockstep: claim one ticket per planning step below the granted budget.
    for (;;) {
        const uint32_t gen = grant_gen_.load(std::memory_order_acquire);  // before g: no lost wake-up
        const uint64_t g = granted_.load(std::memory_order_acquire);
        if (!running_.load(std::memory_order_acquire)) return;
        uint64_t c = claimed_.load(std::memory_order_relaxed);
        if (c >= g) {
            grant_gen_.wait(gen, std::memory_order_acquire);  // the agent grants more (or stop wakes us)
            continue;
        }
        if (!claimed_.compare_exchange_weak(c, c + 1, std::memory_order_acq_rel)) continue;
        pl.step();
        // The ticket that completes the grant wakes the agent.
        if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == g) {
            done_gen_.fetch_add(1, std::memory_order_release);
            done_gen_.notify_all();
        }
    }
}

void Dyna::start() {
    if (running_.exchange(true)) return;
    if (cfg_.timing == PlanTiming::free) model_thread_ = std::thread([this] { model_loop(); });
    const bool lockstep_single = cfg_.timing == PlanTiming::lockstep && cfg_.planners == 1;  // see control_step
    if (!lockstep_single)
        for (int i = 0; i < cfg_.planners; ++i) threads_.emplace_back([this, i] { planner_loop(i); });
}

void Dyna::stop() noexcept {
    if (!running_.exchange(false)) return;
    // Wake lockstep planners waiting for a grant. The grant changes value, so a planner that read
    // running_ == true just before and is about to wait on the old value returns at once; at
    // worst it makes one extra planning step, then sees running_ == false.
    grant_gen_.fetch_add(1, std::memory_order_acq_rel);
    grant_gen_.notify_all();
    for (auto& t : threads_) t.join();
    threads_.clear();
    if (model_thread_.joinable()) model_thread_.join();
}

void Dyna::control_step(uint64_t k) noexcept {
    if (cfg_.timing == PlanTiming::free) return;
    update_model();
    // k steps of one planner on this thread, timed by this thread's CPU clock (a system call per
    // control step; lockstep and inline timing only, which the controller never uses).
    const auto plan_here = [this, k](Planner& pl) noexcept {
        const int64_t t0 = rt::thread_cpu_ns();
        for (uint64_t i = 0; i < k; ++i) pl.step();
        planning_cpu_ns_.fetch_add(static_cast<uint64_t>(rt::thread_cpu_ns() - t0), std::memory_order_relaxed);
    };
    if (cfg_.timing == PlanTiming::inline_) {
        plan_here(*inline_planner_);
        return;
    }
    if (k == 0 || planners_.empty() || !running_.load(std::memory_order_relaxed)) return;
    if (planners_.size() == 1) {
        // One planner in lockstep: its steps run here, on the agent's thread, while the agent
        // would only wait. Same planner, same generator, same sequence of updates as on its own
        // thread, minus two thread hand-overs per control step (measured at ~25 ms each on this
        // loaded 2-core machine, against ~3 ms of planning).
        plan_here(*planners_[0]);
        return;
    }
    const uint64_t target = granted_.load(std::memory_order_relaxed) + k;  // the agent is the only writer
    granted_.store(target, std::memory_order_release);
    grant_gen_.fetch_add(1, std::memory_order_acq_rel);
    grant_gen_.notify_all();
    for (;;) {
        const uint32_t gen = done_gen_.load(std::memory_order_acquire);  // before done_: no lost wake-up
        if (done_.load(std::memory_order_acquire) >= target) break;
        done_gen_.wait(gen, std::memory_order_acquire);
    }
}

DynaStats Dyna::stats() const noexcept {
    DynaStats s;
    auto add = [&s](const PlannerCounters& c) {
        s.planning_steps += c.steps.load(std::memory_order_relaxed);
        s.planning_updates += c.updates.load(std::memory_order_relaxed);
        s.episodes += c.episodes.load(std::memory_order_relaxed);
        s.terminals += c.terminals.load(std::memory_order_relaxed);
        s.unreliable += c.unreliable.load(std::memory_order_relaxed);
        s.failed += c.failed.load(std::memory_order_relaxed);
        s.timeouts += c.timeouts.load(std::memory_order_relaxed);
        s.out_of_range += c.out_of_range.load(std::memory_order_relaxed);
    };
    for (const auto& p : planners_) add(p->counters());
    if (inline_planner_) add(inline_planner_->counters());
    s.model_size = model_->size();
    s.start_states = model_->start_count();
    s.model_published = model_->published_size();
    s.rebuilds = model_->rebuilds();
    s.ring_drops = ring_drops_.load(std::memory_order_relaxed);
    s.store_drops = model_->dropped();
    s.planning_cpu_s = 1e-9 * static_cast<double>(planning_cpu_ns_.load(std::memory_order_relaxed));
    return s;
}

bool Dyna::save_model(const std::string& path) const {
    if (auto* m = dynamic_cast<const LwrModelBase*>(model_.get())) return m->store().save(path) == StoreError::ok;
    return false;
}

bool Dyna::load_model(const std::string& path) {
    auto* m = dynamic_cast<LwrModelBase*>(model_.get());
    if (!m) return false;
    const bool ok = m->store().load(path) == StoreError::ok;
    model_->publish();
    rows_at_publish_ = model_->size();
    return ok;
}

}  // namespace rtdyna::learner
