#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "learner/kd_tree.hpp"
#include "rt/alloc_guard.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using rtdyna::learner::KdTree;
using rtdyna::learner::KnnSearch;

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

// The searches of a built tree against brute force at ε = 0, for queries all over the unit cube.
template <int DIM>
void check_queries(const KdTree<DIM>& tree, const std::vector<float>& pts, int n, int k, const float* period,
                   uint64_t seed) {
    rtdyna::rt::Rng rng(seed + 1);
    for (int t = 0; t < 200; ++t) {
        float q[DIM];
        for (int d = 0; d < DIM; ++d) q[d] = static_cast<float>(rng.uniform());
        // Half of the queries right at a periodic boundary.
        if (t % 2 == 0) q[0] = static_cast<float>(t % 4 == 0 ? 0.001 : 0.999);
        uint32_t idx[64];
        float d2[64];
        const int got = tree.knn_periodic(q, k, 0.0f, period, idx, d2);
        CHECK_EQUAL(std::min(k, n), got);
        const auto ref = brute(pts, n, DIM, q, period);
        for (int i = 0; i < got; ++i) {
            DOUBLES_EQUAL(ref[i].first, d2[i], 1e-5);
            // ... and the index reported is the point at that distance (the tree reorders its copy).
            DOUBLES_EQUAL(distance2(pts, DIM, idx[i], q, period), d2[i], 1e-5);
            for (int j = 0; j < i; ++j) CHECK(idx[j] != idx[i]);  // each point once
        }
    }
}

template <int DIM>
void check_exact_against_brute_force(const float* period, uint64_t seed) {
    const int n = 3000, k = 4 * DIM;
    const auto pts = random_points(n, DIM, seed);
    KdTree<DIM> tree(pts.data(), n, kStride);
    check_queries(tree, pts, n, k, period, seed);
}

// The same for a tree small enough to be scanned whole (choose_search says so).
template <int DIM>
void check_scan_against_brute_force(int n, const float* period, uint64_t seed) {
    const int k = 4 * DIM;
    const auto pts = random_points(n, DIM, seed);
    KdTree<DIM> tree(pts.data(), static_cast<std::size_t>(n), kStride);
    CHECK(tree.choose_search(k, 0.5f, period));
    check_queries(tree, pts, n, k, period, seed);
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

TEST(KdTree, a_small_tree_scanned_whole_agrees_with_brute_force) {
    const float none[8] = {};
    const float one_periodic[8] = {1.0f};
    const float two_periodic[8] = {1.0f, 0, 1.0f};
    check_scan_against_brute_force<2>(60, one_periodic, 21);
    check_scan_against_brute_force<4>(300, two_periodic, 22);
    check_scan_against_brute_force<6>(250, none, 23);
    check_scan_against_brute_force<4>(13, two_periodic, 24);  // fewer points than k: all of them
    check_scan_against_brute_force<4>(16, none, 25);          // exactly k
}

TEST(KdTree, a_scan_of_a_tree_large_enough_to_bound_its_blocks_first_agrees_with_brute_force) {
    // More than kBoundBlocks·k blocks of eight: the scan keeps only the blocks whose nearest point
    // can be among the k, moved to the front, before it narrows the bound and ranks.
    const float none[8] = {};
    const float two_periodic[8] = {1.0f, 0, 1.0f};
    const auto pts = random_points(2500, 4, 26);
    KdTree<4> tree(pts.data(), 2500, kStride);
    CHECK(tree.choose_search(16, 0.0f, two_periodic, KnnSearch::scan));
    check_queries(tree, pts, 2500, 16, two_periodic, 26);
    check_queries(tree, pts, 2500, 16, none, 27);
}

TEST(KdTree, a_scan_among_many_equal_distances_still_returns_the_nearest) {
    // 1500 of 2000 points on one spot: more candidates tie with the k-th distance than their
    // buffer holds, so they are cut back to the best k on the way; ten points nearer still must
    // survive that.
    const int n = 2000, k = 24, nearer = 10;
    std::vector<float> pts(n * kStride, 0.0f);
    for (int i = 0; i < n; ++i) {
        pts[i * kStride + 0] = i < nearer ? 0.24f : i % 4 == 0 ? 0.75f : 0.25f;
        pts[i * kStride + 1] = 0.5f;
    }
    KdTree<4> tree(pts.data(), n, kStride);
    CHECK(tree.choose_search(k, 0.0f, nullptr));
    const float q[4] = {0.24f, 0.5f, 0.0f, 0.0f};  // the nearer points come first in leaf order
    uint32_t idx[64];
    float d2[64];
    CHECK_EQUAL(k, tree.knn(q, k, 0.0f, idx, d2));
    for (int i = 0; i < k; ++i) {
        if (i < nearer) {
            CHECK(idx[i] < static_cast<uint32_t>(nearer));
            DOUBLES_EQUAL(0.0, d2[i], 1e-12);
        } else {
            CHECK(idx[i] >= static_cast<uint32_t>(nearer) && idx[i] % 4 != 0);
            DOUBLES_EQUAL(0.01 * 0.01, d2[i], 1e-7);
        }
        for (int j = 0; j < i; ++j) CHECK(idx[j] != idx[i]);
    }
}

namespace {
// A lattice of 4 points per axis queried at its points: k neighbours end inside a group of
// points at one distance, so no bound can separate the k-th point from the next; the tied
// points are ranked among themselves, each once.
template <int DIM>
void check_scan_of_a_lattice(int k) {
    int n = 1;
    for (int d = 0; d < DIM; ++d) n *= 4;
    std::vector<float> pts(static_cast<std::size_t>(n) * kStride, 0.0f);
    for (int i = 0; i < n; ++i)
        for (int d = 0, c = i; d < DIM; ++d, c /= 4) pts[i * kStride + d] = 0.25f * static_cast<float>(c % 4);
    KdTree<DIM> tree(pts.data(), static_cast<std::size_t>(n), kStride);
    CHECK(tree.choose_search(k, 0.0f, nullptr, KnnSearch::scan));
    const float none[DIM] = {};
    for (int p = 0; p < n; p += 17) {
        const float* q = &pts[static_cast<std::size_t>(p) * kStride];
        const auto ref = brute(pts, n, DIM, q, none);
        uint32_t idx[64];
        float d2[64];
        CHECK_EQUAL(k, tree.knn(q, k, 0.0f, idx, d2));
        for (int i = 0; i < k; ++i) {
            DOUBLES_EQUAL(ref[i].first, d2[i], 1e-7);
            DOUBLES_EQUAL(distance2(pts, DIM, idx[i], q, none), d2[i], 1e-7);
            for (int j = 0; j < i; ++j) CHECK(idx[j] != idx[i]);
        }
    }
}
}  // namespace

TEST(KdTree, a_scan_whose_kth_distance_is_shared_by_many_points_returns_k_of_the_nearest_distances) {
    check_scan_of_a_lattice<4>(16);  // 256 points, the 16th among up to 24 at one distance
    check_scan_of_a_lattice<5>(20);  // 1 024 points: the blocks bounded first, then ranked
}

TEST(KdTree, the_search_is_chosen_from_the_points_scan_when_small_tree_search_when_large) {
    const float two_periodic[8] = {1.0f, 0, 1.0f};
    const auto small = random_points(300, 4, 31);
    KdTree<4> a(small.data(), 300, kStride), b(small.data(), 300, kStride);
    CHECK(a.choose_search(24, 0.5f, two_periodic));
    CHECK(a.scans());
    CHECK(b.choose_search(24, 0.5f, two_periodic));  // the same points, the same verdict
    const auto large = random_points(4000, 2, 32);
    KdTree<2> c(large.data(), 4000, kStride);
    CHECK_FALSE(c.choose_search(12, 0.5f, nullptr));
    CHECK_FALSE(c.scans());
    const int huge = static_cast<int>(KdTree<4>::kScanLimit) + 1;  // never scanned, however dense
    const auto many = random_points(huge, 4, 33);
    KdTree<4> d(many.data(), static_cast<std::size_t>(huge), kStride);
    CHECK_FALSE(d.choose_search(64, 0.5f, two_periodic));
}

TEST(KdTree, a_forced_search_overrides_the_verdict_and_finds_the_same_neighbours_as_the_chosen_one) {
    const float two_periodic[8] = {1.0f, 0, 1.0f};
    const auto pts = random_points(300, 4, 34);
    KdTree<4> chosen(pts.data(), 300, kStride), walked(pts.data(), 300, kStride);
    CHECK(chosen.choose_search(24, 0.0f, two_periodic));
    CHECK_FALSE(walked.choose_search(24, 0.0f, two_periodic, KnnSearch::walk));
    CHECK_FALSE(walked.scans());
    // The probe ran either way: its fraction is the automatic verdict's ground.
    CHECK(chosen.walk_fraction() > KdTree<4>::kScanFraction && chosen.walk_fraction() <= 1.0);
    DOUBLES_EQUAL(chosen.walk_fraction(), walked.walk_fraction(), 0.0);
    for (int p = 0; p < 300; p += 37) {
        const float* q = &pts[static_cast<std::size_t>(p) * kStride];
        uint32_t ia[64], ib[64];
        float da[64], db[64];
        CHECK_EQUAL(24, chosen.knn_periodic(q, 24, 0.0f, two_periodic, ia, da));
        CHECK_EQUAL(24, walked.knn_periodic(q, 24, 0.0f, two_periodic, ib, db));
        for (int i = 0; i < 24; ++i) DOUBLES_EQUAL(da[i], db[i], 1e-6);  // exact both ways
    }
    const auto large = random_points(4000, 2, 32);
    KdTree<2> c(large.data(), 4000, kStride);
    CHECK(c.choose_search(12, 0.5f, nullptr, KnnSearch::scan));
    CHECK(c.walk_fraction() < KdTree<2>::kScanFraction);  // automatic would have walked it
    const int huge = static_cast<int>(KdTree<4>::kScanLimit) + 1;  // past the scan's buffers
    const auto many = random_points(huge, 4, 33);
    KdTree<4> d(many.data(), static_cast<std::size_t>(huge), kStride);
    CHECK_FALSE(d.choose_search(24, 0.5f, two_periodic, KnnSearch::scan));
    DOUBLES_EQUAL(-1.0, d.walk_fraction(), 0.0);
}

TEST(KdTree, a_scanned_search_allocates_nothing) {
    if (!rtdyna::rt::alloc_counting_active()) return;  // sanitizer build: no counting interposer
    const float two_periodic[8] = {1.0f, 0, 1.0f};
    const auto pts = random_points(400, 4, 41);
    KdTree<4> tree(pts.data(), 400, kStride);
    CHECK(tree.choose_search(24, 0.5f, two_periodic));
    rtdyna::rt::Rng rng(42);
    uint32_t idx[64];
    float d2[64];
    rtdyna::rt::AllocGuard guard;
    int found = 0;
    for (int t = 0; t < 1000; ++t) {
        float q[4];
        for (float& x : q) x = static_cast<float>(rng.uniform());
        found += tree.knn_periodic(q, 24, 0.5f, two_periodic, idx, d2);
    }
    CHECK_EQUAL(0u, guard.allocs().allocations());
    CHECK_EQUAL(24 * 1000, found);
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
