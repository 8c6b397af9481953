#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "learner/kd_tree.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using rtdyna::learner::KdTree;

namespace {
constexpr std::size_t kStride = 8;

std::vector<float> random_points(int n, int dim, uint64_t seed) {
    rtdyna::rt::Rng rng(seed);
    std::vector<float> pts(n * kStride, 0.0f);
    for (int i = 0; i < n; ++i)
        for (int d = 0; d < dim; ++d) pts[i * kStride + d] = static_cast<float>(rng.uniform());
    return pts;
}

// Squared distance of point i from q, periodic where period[d] > 0.
float distance2(const std::vector<float>& pts, int dim, uint32_t i, const float* q, const float* period) {
    float s = 0;
    for (int d = 0; d < dim; ++d) {
        float z = std::fabs(pts[i * kStride + d] - q[d]);
        if (period[d] > 0) z = std::min(z, period[d] - z);
        s += z * z;
    }
    return s;
}

// Brute force squared distances, periodic where period[d] > 0; sorted ascending.
std::vector<std::pair<float, uint32_t>> brute(const std::vector<float>& pts, int n, int dim, const float* q,
                                              const float* period) {
    std::vector<std::pair<float, uint32_t>> all;
    for (int i = 0; i < n; ++i) all.push_back({distance2(pts, dim, static_cast<uint32_t>(i), q, period), static_cast<uint32_t>(i)});
    std::sort(all.begin(), all.end());
    return all;
}

template <int DIM>
void check_exact_against_brute_force(const float* period, uint64_t seed) {
    const int n = 3000, k = 4 * DIM;
    const auto pts = random_points(n, DIM, seed);
    KdTree<DIM> tree(pts.data(), n, kStride);
    rtdyna::rt::Rng rng(seed + 1);
    for (int t = 0; t < 200; ++t) {
        float q[DIM];
        for (int d = 0; d < DIM; ++d) q[d] = static_cast<float>(rng.uniform());
        // Half of the queries right at a periodic boundary.
        if (t % 2 == 0) q[0] = static_cast<float>(t % 4 == 0 ? 0.001 : 0.999);
        uint32_t idx[64];
        float d2[64];
        const int got = tree.knn_periodic(q, k, 0.0f, period, idx, d2);
        CHECK_EQUAL(k, got);
        const auto ref = brute(pts, n, DIM, q, period);
        for (int i = 0; i < k; ++i) {
            DOUBLES_EQUAL(ref[i].first, d2[i], 1e-5);
            // ... and the index reported is the point at that distance (the tree reorders its copy).
            DOUBLES_EQUAL(distance2(pts, DIM, idx[i], q, period), d2[i], 1e-5);
        }
    }
}
}  // namespace

TEST_GROUP(KdTree){};

TEST(KdTree, exact_search_agrees_with_brute_force_in_three_and_seven_dimensions) {
    const float none[8] = {};
    check_exact_against_brute_force<3>(none, 1);
    check_exact_against_brute_force<7>(none, 2);
}

TEST(KdTree, periodic_search_finds_neighbours_across_plus_minus_pi) {
    const float one_periodic[8] = {1.0f};
    check_exact_against_brute_force<2>(one_periodic, 5);  // searched by images
    check_exact_against_brute_force<3>(one_periodic, 3);  // by the walk of the cells
    const float two_periodic[8] = {1.0f, 0, 1.0f};
    check_exact_against_brute_force<6>(two_periodic, 4);
}

TEST(KdTree, a_query_just_below_the_boundary_finds_a_point_just_above_it_first) {
    std::vector<float> pts(3 * kStride, 0.0f);
    pts[0 * kStride] = 0.002f;  // just above -π (scaled 0)
    pts[1 * kStride] = 0.5f;
    pts[2 * kStride] = 0.95f;
    KdTree<1> tree(pts.data(), 3, kStride);
    const float period[1] = {1.0f};
    const float q[1] = {0.999f};  // just below +π
    uint32_t idx[2];
    float d2[2];
    CHECK_EQUAL(2, tree.knn_periodic(q, 2, 0.0f, period, idx, d2));
    CHECK_EQUAL(0u, idx[0]);
    DOUBLES_EQUAL(0.003 * 0.003, d2[0], 1e-8);
    CHECK_EQUAL(2u, idx[1]);
}

TEST(KdTree, approximate_search_stays_within_its_error_bound_with_and_without_periodic_axes) {
    const int n = 5000, k = 28;
    const auto pts = random_points(n, 7, 9);
    KdTree<7> tree(pts.data(), n, kStride);
    const float none[8] = {};
    const float two_periodic[8] = {1.0f, 0, 1.0f};
    const float eps = 0.5f;
    rtdyna::rt::Rng rng(10);
    for (const float* period : {none, two_periodic}) {
        for (int t = 0; t < 100; ++t) {
            float q[7];
            for (float& x : q) x = static_cast<float>(rng.uniform());
            if (t % 2 == 0) q[2] = 0.999f;  // near the boundary of a periodic axis
            uint32_t idx[64];
            float d2[64];
            CHECK_EQUAL(k, tree.knn_periodic(q, k, eps, period, idx, d2));
            const auto ref = brute(pts, n, 7, q, period);
            for (int i = 0; i < k; ++i) CHECK(d2[i] <= ref[i].first * (1 + eps) + 1e-6f);
            for (int i = 1; i < k; ++i) CHECK(d2[i - 1] <= d2[i]);
        }
    }
}

namespace {
// nanoflann's own adaptor over strided rows, as the tree was built before it kept a copy.
struct StridedRows {
    const float* pts;
    std::size_t n;
    std::size_t kdtree_get_point_count() const { return n; }
    float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i * kStride + d]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
};
}  // namespace

TEST(KdTree, its_metric_and_result_set_return_exactly_what_nanoflanns_own_return) {
    // KdL2 and KdKnnResult replace nanoflann's L2_Simple_Adaptor and KNNResultSet for speed;
    // the neighbours and their order must not change, approximate search and ties included (a
    // grid of points has many equal distances). The distances may differ in the last bit: the
    // compiler contracts the unrolled sum into fused multiply-adds where it likes.
    const int n = 4000, k = 24;
    auto pts = random_points(n, 6, 11);
    for (int i = 0; i < n / 4; ++i)
        for (int d = 0; d < 6; ++d) pts[i * kStride + d] = std::round(pts[i * kStride + d] * 4) / 4;
    const StridedRows rows{pts.data(), static_cast<std::size_t>(n)};
    using Reference = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, StridedRows, float, uint32_t>,
                                                          StridedRows, 6, uint32_t>;
    Reference ref(6, rows, nanoflann::KDTreeSingleIndexAdaptorParams(12));
    KdTree<6> tree(pts.data(), n, kStride, 12);
    rtdyna::rt::Rng rng(12);
    for (float eps : {0.0f, 0.5f, 2.0f}) {
        for (int t = 0; t < 200; ++t) {
            float q[6];
            for (float& x : q) x = static_cast<float>(t % 3 == 0 ? std::round(rng.uniform() * 4) / 4 : rng.uniform());
            uint32_t idx[64], ridx[64];
            float d2[64], rd2[64];
            nanoflann::KNNResultSet<float, uint32_t, uint32_t> rs(k);
            rs.init(ridx, rd2);
            ref.findNeighbors(rs, q, nanoflann::SearchParams(32, eps, true));
            CHECK_EQUAL(static_cast<int>(rs.size()), tree.knn(q, k, eps, idx, d2));
            for (int i = 0; i < k; ++i) {
                CHECK_EQUAL(ridx[i], idx[i]);
                DOUBLES_EQUAL(rd2[i], d2[i], 1e-6 * rd2[i]);
            }
        }
    }
}
