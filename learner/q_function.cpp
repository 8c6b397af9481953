#include "learner/q_function.hpp"

namespace rtdyna::learner {

void initialise_weights(WeightTable& table, const Problem& p, std::uint64_t seed) noexcept {
    const double g = kTilings;
    table.fill_uniform(static_cast<float>(p.q_init / g), static_cast<float>((p.q_init + p.q_init_spread) / g), seed);
}

QFunction::QFunction(const Problem& problem, WeightTable& table)
    : problem_(&problem), table_(&table), coder_(problem, table.size()) {}

double QFunction::value(const Features& f) const noexcept {
    double sum = 0.0;
    for (uint32_t i : f.idx) sum += table_->load(i);
    return sum;
}

double QFunction::value(const StateVec& s, int a) const noexcept {
    Features f;
    coder_.features(s, a, f);
    return value(f);
}

void QFunction::values(const StateVec& s, double* out, Features* f_out) const noexcept {
    Features local[kMaxActions];
    Features* f = f_out ? f_out : local;
    coder_.features_all(s, f);
    for (int a = 0; a < coder_.action_count(); ++a) out[a] = value(f[a]);
}

void QFunction::update(const Features& f, double step) noexcept {
    const float d = static_cast<float>(step / kTilings);
    for (uint32_t i : f.idx) table_->add(i, d);
}

int QFunction::greedy(const double* q, rt::Rng& rng) const noexcept {
    // One pass, ties broken uniformly: the k-th maximum seen replaces the choice with prob. 1/k.
    int best = 0;
    int ties = 1;
    for (int a = 1; a < coder_.action_count(); ++a) {
        if (q[a] > q[best]) {
            best = a;
            ties = 1;
        } else if (q[a] == q[best]) {
            ++ties;
            if (rng.below(static_cast<uint32_t>(ties)) == 0) best = a;
        }
    }
    return best;
}

int QFunction::epsilon_greedy(const double* q, double epsilon, rt::Rng& rng) const noexcept {
    if (epsilon > 0.0 && rng.uniform() < epsilon)
        return static_cast<int>(rng.below(static_cast<uint32_t>(coder_.action_count())));
    return greedy(q, rng);
}

int QFunction::epsilon_greedy(const StateVec& s, double epsilon, rt::Rng& rng) const noexcept {
    double q[kMaxActions];
    values(s, q);
    return epsilon_greedy(q, epsilon, rng);
}

}  // namespace rtdyna::learner
