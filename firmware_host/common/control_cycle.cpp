// The control thread's tick. THREAD: control, for every function in this file except the
// constructor: noexcept, no allocation, no lock, no system call but the driver's bus I/O and the
// clock (clock_gettime is a vDSO call). The two getrusage calls that measure the thread's minor
// faults (first and last tick) are the only exception, and they are instrumentation.
#include "firmware_host/common/control_cycle.hpp"

#include <algorithm>
#include <cmath>

#include "learner/transition_store.hpp"  // wrap_angle

namespace rtdyna::fw {

const char* to_string(StopReason r) noexcept {
    switch (r) {
        case StopReason::None: return "running";
        case StopReason::Duration: return "duration reached";
        case StopReason::Signal: return "signal";
        case StopReason::WatchdogGaveUp: return "watchdog gave up";
        case StopReason::ResetTimeout: return "reset timeout";
        case StopReason::MaxTicks: return "tick limit";
    }
    return "?";
}

ControlCycle::ControlCycle(const CycleDeps& deps, const CycleParams& params, uint64_t seed)
    : d_(deps), p_(params), watchdog_(params.watchdog), rng_(seed), wake_to_cmd_(10000) {
    rng_snapshot_.store(rng_.state());
    if (p_.ticks_per_step < 1) p_.ticks_per_step = 1;
    if (p_.tick_ns < 1) p_.tick_ns = 1;
    step_ns_ = p_.tick_ns * p_.ticks_per_step;
    reset_timeout_ticks_ = static_cast<uint64_t>(std::ceil(p_.reset.timeout_s * 1e9 / static_cast<double>(step_ns_)));
}

bool ControlCycle::tick(const rt::CycleInfo& c) noexcept {
    if (t0_ns_ < 0) {
        t0_ns_ = c.deadline_ns;
        alloc0_ = rt::thread_alloc_stats();
        faults0_ = rt::thread_minor_faults();
        measured_ = true;
    }
    ++tick_;
    counters_.ticks.store(tick_, std::memory_order_relaxed);
    wake_ns_ = c.wake_ns;
    cmd_ns_ = 0;
    flags_ = 0;
    elapsed_ns_.store(c.wake_ns - t0_ns_, std::memory_order_relaxed);
    // A tick acts when it is the first of a new control step, counted from the deadlines and not
    // from the ticks run: an overrun skips deadlines, and counting ticks would make every later
    // step late by them (a 5-tick step of 10 ms, not 5 ms, when every other deadline is skipped).
    const int64_t step_index = (c.deadline_ns - t0_ns_) / step_ns_;
    const bool acting = step_index != last_step_index_;
    last_step_index_ = step_index;

    d_.driver->poll(c.wake_ns);
    boards::BoardState st;
    const bool fresh = d_.driver->latest(st);
    if (fresh) {
        flags_ |= kCycleFresh;
        fresh_since_step_ = true;
    }

    if (d_.stop && d_.stop->load(std::memory_order_relaxed)) {
        finish(StopReason::Signal);
        return false;
    }
    // The tick whose period would end at or past the duration is the last one (as many ticks as
    // duration / tick when none overruns).
    if (p_.duration_ns > 0 && c.deadline_ns - t0_ns_ + p_.tick_ns >= p_.duration_ns) {
        finish(StopReason::Duration);
        return false;
    }

    // Watchdog: every tick.
    WatchdogInput win;
    win.fresh = fresh;
    const boards::Faults f = d_.driver->faults();
    win.fault_bits = f.bits;
    win.heartbeat_age_ns = d_.driver->counters().heartbeat_age_ns;
    win.decode_errors = d_.driver->counters().decode_error_total();
    if (d_.bus) {
        const hal::BusState bs = d_.bus->state();
        win.bus_off = bs == hal::BusState::BusOff || bs == hal::BusState::Down;
    }
    const WatchdogOutput w = watchdog_.step(win);
    if (w.request_enable) {
        d_.driver->enable();  // sends a zero-setpoint command with the enable bit: log it as such
        flags_ |= kCycleZeroed;
    }
    if (w.tripped) event(EventKind::Fault, to_string(w.fault), static_cast<int32_t>(w.fault));
    if (w.command != SafeCommand::Normal) {
        if (w.command == SafeCommand::EStop) d_.driver->estop();
        else send_zero();
        flags_ |= kCycleFault | kCycleZeroed;
        if (watchdog_.mode() != WatchdogMode::Starting) counters_.fault_ticks.fetch_add(1, std::memory_order_relaxed);
        if (phase_ == CyclePhase::Episode) {
            learner::StateVec s;
            to_state(st, s);
            end_episode(EpisodeEnd::Fault, s, 0.0);
        }
        if (phase_ != CyclePhase::Starting) phase_ = CyclePhase::Starting;
        if (w.give_up) {
            event(EventKind::GaveUp, to_string(w.fault), static_cast<int32_t>(w.fault));
            finish(StopReason::WatchdogGaveUp);
            return false;
        }
        if (acting) log_cycle(c, st, -1, 0.0);
        return true;
    }
    if (w.recovered) {
        if (watchdog_.recoveries() > 0) event(EventKind::Recovered, to_string(watchdog_.last_fault()));
        begin_reset();
    }

    // Safety limits: every tick with a fresh state.
    if (fresh) {
        const LimitCheck lc = check_state(p_.limits, st.x, st.dim);
        const bool position = lc.hit == LimitHit::PositionLow || lc.hit == LimitHit::PositionHigh;
        // While resetting, a joint outside its workspace is being brought back: only a speed or
        // a non-finite reading stops the reset controller.
        if (!lc.ok() && !(phase_ == CyclePhase::Resetting && position)) {
            send_zero();
            counters_.limit_hits.fetch_add(1, std::memory_order_relaxed);
            event(EventKind::Limit, to_string(lc.hit), static_cast<int32_t>(lc.hit), lc.index, lc.value);
            if (phase_ == CyclePhase::Episode) {
                learner::StateVec s;
                to_state(st, s);
                end_episode(EpisodeEnd::Limit, s, 0.0);
                begin_reset();
            }
            if (acting) log_cycle(c, st, -1, 0.0);
            return true;
        }
    }

    if (!acting) return true;
    // The step's state is new if one arrived on any tick since the last step (st is the newest).
    const bool step_fresh = fresh_since_step_;
    fresh_since_step_ = false;
    if (phase_ == CyclePhase::Resetting) {
        reset_tick(st, step_fresh);
        if (phase_ == CyclePhase::Stopped) return false;
    }
    if (phase_ == CyclePhase::Episode) {
        if (step_fresh) {
            act(c, st);
        } else {
            // The newest state is old: hold the last action (it also feeds the board's watchdog)
            // and learn nothing from a stale reading.
            if (started_) send_action(a_);
            else send_zero();
            log_cycle(c, st, started_ ? static_cast<int8_t>(a_) : -1, 0.0);
        }
        return true;
    }
    log_cycle(c, st, -1, 0.0);
    return true;
}

void ControlCycle::act(const rt::CycleInfo& c, const boards::BoardState& st) noexcept {
    learner::StateVec s;
    to_state(st, s);
    if (!started_) {
        started_ = true;
        steps_ = 0;
        return_ = 0.0;
        episode_t0_s_ = static_cast<double>(c.wake_ns - t0_ns_) * 1e-9;
        planning_at_start_ = d_.planning_updates ? d_.planning_updates(d_.planning_ctx) : 0;
        a_ = d_.agent->begin_episode(s, test_, rng_);
        s_ = s;
        send_action(a_);
        counters_.steps.fetch_add(1, std::memory_order_relaxed);
        log_cycle(c, st, static_cast<int8_t>(a_), 0.0);
        return;
    }
    // Reward and termination of the step (s_, a_) -> s (the task's), then SARSA(lambda).
    const double r = d_.env->reward(s_, a_, s);
    const bool terminal = d_.env->terminal(s);
    ++steps_;
    return_ += r;
    const bool timeout = !terminal && steps_ >= p_.steps_per_trial;
    // The command leaves as soon as a' is known; the TD update (the costly half of the step,
    // Eq. 8 over the traces) runs after it, so it is not in the wake-to-command time.
    const int a = d_.agent->choose(r, s, terminal, rng_);
    if (terminal || timeout) {
        send_zero();
        d_.agent->learn();
        log_cycle(c, st, -1, r);
        end_episode(terminal ? EpisodeEnd::Terminal : EpisodeEnd::Timeout, s, r);
        begin_reset();
        return;
    }
    s_ = s;
    a_ = a;
    send_action(a);
    d_.agent->learn();
    counters_.steps.fetch_add(1, std::memory_order_relaxed);
    log_cycle(c, st, static_cast<int8_t>(a), r);
}

void ControlCycle::end_episode(EpisodeEnd how, const learner::StateVec& s, double) noexcept {
    if (!started_) return;
    switch (how) {
        case EpisodeEnd::Terminal: d_.agent->end_episode(false); break;
        case EpisodeEnd::Limit:
            if (!std::isnan(p_.limit_penalty)) {
                // The task's penalty on an absorbing state: the model and Q learn that it is bad.
                d_.agent->step(p_.limit_penalty, s, true, rng_);
                return_ += p_.limit_penalty;
                ++steps_;
                d_.agent->end_episode(false);
            } else {
                d_.agent->end_episode(true);  // cut like a time-out: no reward for stopping early
            }
            break;
        default: d_.agent->end_episode(true); break;
    }
    started_ = false;
    LogRecord rec;
    rec.kind = LogRecord::Kind::Episode;
    rec.episode.episode = episode_;
    rec.episode.test = test_ ? 1 : 0;
    rec.episode.end = how;
    rec.episode.steps = static_cast<uint32_t>(steps_);
    rec.episode.ret = return_;
    rec.episode.t_start_s = episode_t0_s_;
    rec.episode.t_end_s = static_cast<double>(wake_ns_ - t0_ns_) * 1e-9;
    const uint64_t pu = d_.planning_updates ? d_.planning_updates(d_.planning_ctx) : 0;
    rec.episode.planning_updates = pu - planning_at_start_;
    if (d_.logger && !d_.logger->push(rec)) counters_.log_drops.fetch_add(1, std::memory_order_relaxed);
    counters_.episodes.fetch_add(1, std::memory_order_relaxed);
    if (test_) {
        counters_.test_trials.fetch_add(1, std::memory_order_relaxed);
        if (complete_test(rec.episode)) {
            counters_.last_test_return.store(return_, std::memory_order_relaxed);
            counters_.have_test.store(true, std::memory_order_relaxed);
        }
        learning_since_test_ = 0;
    } else {
        ++learning_since_test_;
    }
    ++episode_;
    rng_snapshot_.store(rng_.state());
}

void ControlCycle::begin_reset() noexcept {
    phase_ = CyclePhase::Resetting;
    started_ = false;
    test_ = learning_since_test_ >= static_cast<uint32_t>(p_.test_every);
    const learner::StateVec t = d_.env->start(rng_);
    target_ = t;
    reset_ticks_ = 0;
    settled_ = 0;
    counters_.resets.fetch_add(1, std::memory_order_relaxed);
}

void ControlCycle::reset_tick(const boards::BoardState& st, bool fresh) noexcept {
    flags_ |= kCycleReset;
    const learner::Problem& pr = *d_.problem;
    // Ask (again) every reset_retry_ticks; a virtual board jumps there.
    if (d_.virtual_reset && reset_ticks_ % p_.reset_retry_ticks == 0) {
        double x[learner::kMaxStateDim];
        for (int i = 0; i < learner::kMaxStateDim; ++i) x[i] = target_[static_cast<std::size_t>(i)];
        d_.virtual_reset = d_.driver->request_reset(x);  // false: a real rig, use the controller below
    }
    ++reset_ticks_;
    bool there = fresh;
    double u[learner::kMaxActionDim] = {};
    for (int i = 0; i < pr.state_dim && i < st.dim; i += 2) {
        double dp = st.x[i] - target_[static_cast<std::size_t>(i)];
        if (pr.periodic[static_cast<std::size_t>(i)]) dp = learner::wrap_angle(dp);
        const double v = i + 1 < st.dim ? st.x[i + 1] - target_[static_cast<std::size_t>(i + 1)] : 0.0;
        if (std::fabs(dp) > p_.reset.settle_position || std::fabs(v) > p_.reset.settle_velocity) there = false;
        // PD on the actuated joints (joint j driven by actuator j), bounded by the limits and the
        // task's action range: a slow, bounded move back, never a jerk.
        const int j = i / 2;
        if (j < pr.action_dim) {
            double uj = -p_.reset.kp * dp - p_.reset.kd * v;
            const double lo = std::max(pr.action_lo[static_cast<std::size_t>(j)], -p_.limits.command_max[static_cast<std::size_t>(j)]);
            const double hi = std::min(pr.action_hi[static_cast<std::size_t>(j)], p_.limits.command_max[static_cast<std::size_t>(j)]);
            u[j] = std::clamp(uj, lo, hi);
        }
    }
    if (!d_.virtual_reset) {
        d_.driver->command(u);
        for (int j = 0; j < learner::kMaxActionDim; ++j) u_[j] = u[j];
        cmd_ns_ = rt::monotonic_ns();
    } else {
        send_zero();
    }
    settled_ = there ? settled_ + 1 : 0;
    // A virtual board is there at once; a real rig must stay there for a few steps.
    if (settled_ >= (d_.virtual_reset ? 1 : 10)) {
        event(EventKind::ResetDone, test_ ? "test trial" : "learning trial");
        phase_ = CyclePhase::Episode;
        started_ = false;
        return;
    }
    if (reset_ticks_ >= reset_timeout_ticks_) {
        event(EventKind::ResetTimeout, "rig not at the start state in time");
        stop_reason_ = StopReason::ResetTimeout;
        finish(StopReason::ResetTimeout);
    }
}

void ControlCycle::send_zero() noexcept {
    const double z[learner::kMaxActionDim] = {};
    d_.driver->command(z);
    for (double& v : u_) v = 0.0;
    cmd_ns_ = rt::monotonic_ns();
    flags_ |= kCycleZeroed;
    counters_.zero_commands.fetch_add(1, std::memory_order_relaxed);
}

void ControlCycle::send_action(int a) noexcept {
    const learner::ActionVec& av = d_.problem->actions[static_cast<std::size_t>(a)];
    double u[learner::kMaxActionDim] = {};
    for (int j = 0; j < d_.problem->action_dim; ++j) u[j] = av[static_cast<std::size_t>(j)];
    const LimitCheck lc = check_command(p_.limits, u, d_.problem->action_dim);
    if (!lc.ok()) {
        // An action beyond the rig's command limit (a task/limits mismatch): never sent.
        counters_.limit_hits.fetch_add(1, std::memory_order_relaxed);
        event(EventKind::Limit, "Command", static_cast<int32_t>(lc.hit), lc.index, lc.value);
        send_zero();
        return;
    }
    d_.driver->command(u);
    for (int j = 0; j < learner::kMaxActionDim; ++j) u_[j] = u[j];
    cmd_ns_ = rt::monotonic_ns();
    wake_to_cmd_.record_ns(cmd_ns_ - wake_ns_, tick_);
}

void ControlCycle::to_state(const boards::BoardState& st, learner::StateVec& s) const noexcept {
    const learner::Problem& pr = *d_.problem;
    for (int i = 0; i < learner::kMaxStateDim; ++i) {
        double v = i < st.dim && i < pr.state_dim ? st.x[i] : 0.0;
        // Encoders count turns; the task and the learner see angles in [-pi, pi).
        if (pr.periodic[static_cast<std::size_t>(i)]) v = learner::wrap_angle(v);
        s[static_cast<std::size_t>(i)] = v;
    }
}

void ControlCycle::event(EventKind k, const char* text, int32_t code, int32_t index, double value) noexcept {
    if (!d_.logger) return;
    LogRecord r;
    r.kind = LogRecord::Kind::Event;
    r.event.kind = k;
    r.event.t_ns = wake_ns_ - (t0_ns_ < 0 ? wake_ns_ : t0_ns_);
    r.event.code = code;
    r.event.index = index;
    r.event.value = value;
    std::size_t i = 0;
    for (; text && text[i] && i + 1 < sizeof r.event.text; ++i) r.event.text[i] = text[i];
    r.event.text[i] = '\0';
    if (!d_.logger->push(r)) counters_.log_drops.fetch_add(1, std::memory_order_relaxed);
}

void ControlCycle::finish(StopReason why) noexcept {
    // Motors first: zero output and the drive disabled, then tell the signal thread.
    d_.driver->zero();
    cmd_ns_ = rt::monotonic_ns();
    if (d_.zeroed) d_.zeroed->store(true, std::memory_order_release);
    if (phase_ == CyclePhase::Episode && started_) {
        learner::StateVec s;
        boards::BoardState st;
        d_.driver->latest(st);
        to_state(st, s);
        end_episode(EpisodeEnd::Stopped, s, 0.0);
    }
    phase_ = CyclePhase::Stopped;
    stop_reason_ = why;
    event(EventKind::Stop, to_string(why));
    if (measured_) {
        rt_allocs_ = (rt::thread_alloc_stats() - alloc0_).allocations();
        const long f = rt::thread_minor_faults();
        rt_faults_ = (f >= 0 && faults0_ >= 0) ? f - faults0_ : 0;
    }
}

void ControlCycle::log_cycle(const rt::CycleInfo& c, const boards::BoardState& st, int8_t action, double reward) noexcept {
    if (!d_.logger) return;
    LogRecord r;
    r.kind = LogRecord::Kind::Cycle;
    CycleRecord& cr = r.cycle;
    cr.cycle = tick_;
    cr.t_ns = c.wake_ns - t0_ns_;
    cr.episode = episode_;
    cr.test = test_ ? 1 : 0;
    cr.dim = static_cast<uint8_t>(st.dim);
    cr.action = action;
    cr.flags = flags_;
    for (int i = 0; i < st.dim && i < 6; ++i) cr.x[i] = static_cast<float>(st.x[i]);
    cr.u[0] = static_cast<float>(u_[0]);
    cr.u[1] = static_cast<float>(u_[1]);
    cr.reward = static_cast<float>(reward);
    cr.wake_latency_ns = static_cast<uint32_t>(c.latency_ns > 0 ? c.latency_ns : 0);
    const int64_t now = rt::monotonic_ns();
    cr.cycle_time_ns = static_cast<uint32_t>(now - c.wake_ns);
    cr.wake_to_cmd_ns = cmd_ns_ ? static_cast<uint32_t>(cmd_ns_ - c.wake_ns) : 0;
    if (!d_.logger->push(r)) counters_.log_drops.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace rtdyna::fw
