#pragma once
// k-nearest-neighbour search for the LWR model: a nanoflann 1.4.3 kd-tree with a compile-time
// dimension (DIM = dim S + dim A: 3, 6, 7, 5 for the four tasks; with DIM = -1 every query would
// allocate), over the float input rows of a TransitionStore, plus periodic distance on angles.
//
// Periodic distance. nanoflann's own search cannot do it: it prunes a subtree with the distance
// to the splitting plane alone, and the wrapped distance to a plane is not a lower bound on the
// wrapped distance to the points behind it. So knn_periodic walks nanoflann's tree itself and
// keeps each node's cell (the root's bounding box, narrowed by every split on the way down): the
// periodic distance from the query to a cell's interval on an axis, the shorter of the way inside
// the period and the way around it, is a true lower bound for every point of the cell, so the
// usual pruning (lower bound × (1 + ε) against the k-th distance) stays exact at ε = 0 and keeps
// the ε guarantee. A point is met once, at its periodic distance. Trees of one or two dimensions
// (the pendulum's) instead search the query and its images across the nearer boundaries with
// nanoflann and merge the results (knn_images), which is cheaper there.
//
// Small trees. With k = 4·dim neighbours in a few hundred points, a search visits most leaves
// anyway, and a leaf visit costs more than a point scanned. So a tree whose builder calls
// choose_search() may instead compute every point's distance and select the k nearest (scan(),
// exact). The choice is made once per tree, from its points.
//
// Thread-safety: a built tree is immutable and its queries are const (clean under TSan from many
// threads); building allocates and must happen before the tree is shared (LwrModel does that).
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <immintrin.h>
#endif
#include <nanoflann.hpp>

namespace rtdyna::learner {

// The tree's own copy of its points: DIM floats each, contiguous (a tree over a subset of the
// store reads no row list and no stride while it searches).
template <int DIM>
struct KdDataset {
    const float* pts = nullptr;
    std::size_t n = 0;
    std::size_t kdtree_get_point_count() const { return n; }
    float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i * DIM + d]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
};

// nanoflann's L2_Simple_Adaptor with the dimension as a compile-time constant, so the distance
// loop is unrolled (nanoflann passes it as a run-time size). The sum runs in the same order; only
// the compiler's choice of fused multiply-adds can move a distance by its last bit (the KdTree
// test compares the neighbours with nanoflann's own metric and result set).
template <int DIM>
struct KdL2 {
    using ElementType = float;
    using DistanceType = float;
    const KdDataset<DIM>& data;
    explicit KdL2(const KdDataset<DIM>& d) : data(d) {}
    float evalMetric(const float* a, uint32_t b, std::size_t) const noexcept {
        float r = 0;
        #pragma GCC unroll 8
        for (int i = 0; i < DIM; ++i) {
            const float d = a[i] - data.kdtree_get_pt(b, static_cast<std::size_t>(i));
            r += d * d;
        }
        return r;
    }
    template <typename U, typename V>
    float accum_dist(const U a, const V b, std::size_t) const noexcept {
        return (a - b) * (a - b);
    }
};

// nanoflann's KNNResultSet with the same order (a new point goes behind equal distances) and
// one test per shift instead of two. A leaf offers points against the worst distance as it was
// when the leaf was entered, so a point no closer than the current worst is turned away first.
class KdKnnResult {
public:
    KdKnnResult(uint32_t capacity, uint32_t* idx, float* d2) : idx_(idx), d2_(d2), cap_(capacity) {
        d2_[cap_ - 1] = std::numeric_limits<float>::max();
    }
    uint32_t size() const noexcept { return n_; }
    bool full() const noexcept { return n_ == cap_; }
    float worstDist() const noexcept { return d2_[cap_ - 1]; }
    bool addPoint(float d, uint32_t i) noexcept {
        if (n_ == cap_ && !(d2_[cap_ - 1] > d)) return true;
        uint32_t p = n_ < cap_ ? n_ : cap_ - 1;
        for (; p > 0 && d2_[p - 1] > d; --p) {
            d2_[p] = d2_[p - 1];
            idx_[p] = idx_[p - 1];
        }
        d2_[p] = d;
        idx_[p] = i;
        if (n_ < cap_) ++n_;
        return true;  // the search goes on
    }

private:
    uint32_t* idx_;
    float* d2_;
    uint32_t cap_;
    uint32_t n_ = 0;
};

// How KdTree::choose_search decides (LwrConfig::search, `learn bench-planning --knn-search`).
enum class KnnSearch : uint8_t { automatic, scan, walk };

// The scan's ranking of its few candidates (KdTree::scan, stage 3), apart from the tree's
// dimension so that it is built once, not once per task.
namespace kd_rank {
using I4 = int32_t __attribute__((vector_size(16)));
using I8 = int32_t __attribute__((vector_size(32)));

// The sum of the lanes, by halves (GCC makes eight extractions of the plain sum).
inline int32_t sum_lanes(I8 v) noexcept {
    I4 s = __builtin_shufflevector(v, v, 0, 1, 2, 3) + __builtin_shufflevector(v, v, 4, 5, 6, 7);
    s += __builtin_shufflevector(s, s, 2, 3, 0, 1);
    s += __builtin_shufflevector(s, s, 1, 0, 3, 2);
    return s[0];
}

// Sorts n keys ascending, n <= 8 NV, given in ascending order of position (their low
// bits, as the scan gathers them): each key's place is the number of keys below it, counted
// without a data-dependent branch. Counted on the distances' bits alone, eight to a
// comparison: key j is below key i when d_j < d_i, or d_j = d_i and j < i, which for whole
// numbers is d_j < d_i + [j < i]. The groups of eight are a compile-time count, so that the
// count of each key is one straight run of instructions (with a run-time count, the loop's
// own control took as many instructions as its comparisons).
template <std::size_t NV>
void sort_groups(uint64_t* keys, std::size_t n) noexcept {
    static constexpr I8 kLaneI8 = {0, 1, 2, 3, 4, 5, 6, 7};
    I8 d[NV];
    for (std::size_t g = 0; g < NV; ++g)
        for (int l = 0; l < 8; ++l) {
            const std::size_t i = 8 * g + static_cast<std::size_t>(l);
            // A distance's bits are below 2^31 - 1 (a float's sign bit clear), so padding
            // never counts as below.
            d[g][l] = i < n ? static_cast<int32_t>(keys[i] >> 32) : std::numeric_limits<int32_t>::max();
        }
    uint64_t out[8 * NV];
    for (std::size_t i = 0; i < n; ++i) {
        const I8 di = I8{} + static_cast<int32_t>(keys[i] >> 32), at = I8{} + static_cast<int32_t>(i);
        I8 below = {};  // -1 per key below
        #pragma GCC unroll 16
        for (std::size_t g = 0; g < NV; ++g) below += d[g] < di - (kLaneI8 + static_cast<int32_t>(8 * g) < at);
        out[static_cast<std::size_t>(-sum_lanes(below))] = keys[i];
    }
    std::copy(out, out + n, keys);
}
template <std::size_t... G>
void sort(uint64_t* keys, std::size_t n, std::index_sequence<G...>) noexcept {
    const std::size_t nv = (n + 7) / 8;
    ((nv == G + 1 ? sort_groups<G + 1>(keys, n) : void()), ...);
}
}  // namespace kd_rank

template <int DIM>
class KdTree {
public:
    static_assert(DIM > 0, "compile-time dimension only: DIM = -1 allocates per query");
    using Dataset = KdDataset<DIM>;
    using Index = nanoflann::KDTreeSingleIndexAdaptor<KdL2<DIM>, Dataset, DIM, uint32_t>;

    // Builds the tree over rows [0, n) of `stride` floats (rows rows[0 .. n) when a row list is
    // given), whose first DIM floats are the coordinates, copied into the tree. Allocates; not for
    // the real-time path. Indices returned by the searches are those row numbers.
    KdTree(const float* pts, std::size_t n, std::size_t stride, std::size_t leaf_size = 12,
           const uint32_t* rows = nullptr)
        : own_(compact(pts, n, stride, rows)), data_{own_.data(), n},
          index_(DIM, data_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size)) {
        to_leaf_order(rows);
    }
    KdTree(const KdTree&) = delete;
    KdTree& operator=(const KdTree&) = delete;

    std::size_t size() const noexcept { return data_.n; }

    // The builder, once, before the tree is shared: should searches for k neighbours scan every
    // point (scan(), exact) rather than search the tree? Yes when the tree search, for a few of
    // the tree's own points as queries, examines more than kScanFraction of the points: in a
    // small tree, k neighbours lie in most of the leaves, and a leaf visit costs more than a
    // scanned point. Depends on the points alone, so a lockstep run stays deterministic.
    // period as for knn_periodic (nullptr: none). how: that verdict (automatic), or one way
    // forced, to measure where the two cost the same (a scan only up to kScanLimit points).
    // Returns the verdict.
    bool choose_search(int k, float eps, const float* period, KnnSearch how = KnnSearch::automatic) noexcept {
        scan_ = false;
        walk_fraction_ = -1.0;
        const std::size_t n = data_.n;
        if (n == 0 || n > kScanLimit || k <= 0 || k > kMaxK) return false;
        constexpr std::size_t kProbes = 8;
        std::size_t examined = 0;
        uint32_t idx[kMaxK];
        float d2[kMaxK];
        for (std::size_t p = 0; p < kProbes; ++p) {
            const float* q = own_.data() + (2 * p + 1) * n / (2 * kProbes) * DIM;
            Walk w = start_walk(q, k, eps, period, idx, d2);
            w.visit(index_.root_node, w.root_bound);
            examined += w.examined;
        }
        walk_fraction_ = static_cast<double>(examined) / static_cast<double>(kProbes * n);
        scan_ = how == KnnSearch::automatic ? walk_fraction_ > kScanFraction : how == KnnSearch::scan;
        return scan_;
    }
    bool scans() const noexcept { return scan_; }
    // The fraction of the points choose_search's probe walks examined; -1 when it did not probe
    // (a tree past kScanLimit, or k out of range).
    double walk_fraction() const noexcept { return walk_fraction_; }

    // Euclidean k nearest of q (sorted ascending, squared distances). eps: approximate search,
    // every reported distance² is within (1 + eps) of the true one (nanoflann prunes on squared
    // distances). Returns the number found (< k only if the tree holds fewer points).
    // Any thread; allocation-free; const.
    int knn(const float* q, int k, float eps, uint32_t* idx, float* d2) const noexcept {
        if (data_.n == 0 || k <= 0) return 0;
        if (scan_) return scan(q, k, nullptr, idx, d2);
        KdKnnResult rs(static_cast<uint32_t>(k), idx, d2);
        index_.findNeighbors(rs, q, nanoflann::SearchParams(32, eps, true));
        const int n = static_cast<int>(rs.size());
        for (int i = 0; i < n; ++i) idx[i] = ids_[idx[i]];
        return n;
    }

    // Periodic k nearest (see the header comment). period[j] > 0 marks a periodic axis whose
    // coordinates lie in [0, period[j]) (the store's wrapped, scaled angles); q must be too.
    // The same ε guarantee as knn. Returns the number found; idx/d2 sorted by the periodic
    // distance. Any thread; allocation-free; const.
    int knn_periodic(const float* q, int k, float eps, const float* period, uint32_t* idx, float* d2) const noexcept {
        if (data_.n == 0 || k <= 0) return 0;
        if (scan_) return scan(q, k, period, idx, d2);
        if constexpr (DIM < 3) return knn_images(q, k, eps, period, idx, d2);
        bool any = false;
        for (int j = 0; j < DIM; ++j) any = any || period[j] > 0.0f;
        if (!any) return knn(q, k, eps, idx, d2);
        Walk w = start_walk(q, k, eps, period, idx, d2);
        w.visit(index_.root_node, w.root_bound);
        const int n = static_cast<int>(w.result.size());
        for (int i = 0; i < n; ++i) idx[i] = ids_[idx[i]];
        return n;
    }

    static constexpr int kMaxK = 64;
    // Trees of at most this many points may be scanned whole instead of searched (choose_search).
    // The fraction is where the two ways plan equally fast on the four tasks' models, measured
    // with `make bench-knn-search` since the scan's selection lost its mispredicted branches
    // (docs/RESULTS.md, "The scan's threshold measured again"): the scan is the faster above
    // 0.07-0.10 of the points examined, by task, and at 0.10 almost no tree that walks faster
    // is scanned. Moving it moves learning curves: the scan is exact, the walk approximate at
    // eps > 0, so a tree that changes sides finds other neighbours for some queries (0.15 -> 0.10
    // moved the cart-pole's lockstep run 1 from a rise at 100.2 s to 103.1 s; docs/RESULTS.md).
    static constexpr std::size_t kScanLimit = 4096;
    static constexpr double kScanFraction = 0.10;

    // Merge sorted (b) into sorted (a, size na, capacity k): union by index, smaller distance.
    // Returns the new size of a.
    static int merge(uint32_t* ai, float* ad, int na, int k, const uint32_t* bi, const float* bd, int nb) noexcept {
        for (int t = 0; t < nb; ++t) {
            int found = -1;
            for (int s = 0; s < na; ++s)
                if (ai[s] == bi[t]) { found = s; break; }
            if (found >= 0) {
                if (bd[t] >= ad[found]) continue;
                // remove it, reinsert below with the smaller distance
                for (int s = found; s + 1 < na; ++s) { ai[s] = ai[s + 1]; ad[s] = ad[s + 1]; }
                --na;
            } else if (na == k && bd[t] >= ad[na - 1]) {
                continue;
            }
            if (na == k) --na;  // drop the current worst
            int pos = na;
            while (pos > 0 && ad[pos - 1] > bd[t]) { ai[pos] = ai[pos - 1]; ad[pos] = ad[pos - 1]; --pos; }
            ai[pos] = bi[t];
            ad[pos] = bd[t];
            ++na;
        }
        return na;
    }

    // The same result as merge() when no index is in both (the trees of two actions hold
    // different rows): one pass over both lists, a's entry first among equal distances.
    static int merge_disjoint(uint32_t* ai, float* ad, int na, int k, const uint32_t* bi, const float* bd,
                              int nb) noexcept {
        uint32_t ri[kMaxK];
        float rd[kMaxK];
        int i = 0, j = 0, n = 0;
        for (; n < k && (i < na || j < nb); ++n) {
            if (j >= nb || (i < na && ad[i] <= bd[j])) {
                ri[n] = ai[i];
                rd[n] = ad[i++];
            } else {
                ri[n] = bi[j];
                rd[n] = bd[j++];
            }
        }
        std::copy(ri, ri + n, ai);
        std::copy(rd, rd + n, ad);
        return n;
    }

private:
    using Node = typename Index::Node;
    using V4 = float __attribute__((vector_size(16)));  // GCC vector extension: SSE2 or NEON
    static constexpr V4 kLane = {0, 1, 2, 3};
    using V8 = float __attribute__((vector_size(32)));  // AVX, or two SSE2 / NEON halves
    static constexpr V8 kLane8 = {0, 1, 2, 3, 4, 5, 6, 7};
    static constexpr float kInf = std::numeric_limits<float>::infinity();

    // The query and the periods (infinite where not periodic; period may be null: none), one
    // vector per axis with every lane the same.
    template <class V>
    static void broadcast(const float* q, const float* period, V* qv, V* pv) noexcept {
        for (int j = 0; j < DIM; ++j) {
            // A non-periodic axis has an infinite period: the way around is never the shorter.
            const float p = period && period[j] > 0.0f ? period[j] : kInf;
            qv[j] = V{} + q[j];
            pv[j] = V{} + p;
        }
    }

    // |v| by clearing the sign bits: one instruction, where a compare and a select took three.
    using I4 = int32_t __attribute__((vector_size(16)));
    using I8 = int32_t __attribute__((vector_size(32)));
    template <class V>
    static V abs(V v) noexcept {
        using I = std::conditional_t<sizeof(V) == sizeof(I4), I4, I8>;
        return reinterpret_cast<V>(reinterpret_cast<I>(v) & 0x7fffffff);
    }

    // Bit m set when lane m of the comparison c (all ones or zero per lane) holds.
    static unsigned lane_mask(I8 c) noexcept {
#if defined(__AVX__)
        return static_cast<unsigned>(_mm256_movemask_ps(reinterpret_cast<__m256>(c)));
#elif defined(__SSE2__)
        const I4 lo = {c[0], c[1], c[2], c[3]}, hi = {c[4], c[5], c[6], c[7]};
        return static_cast<unsigned>(_mm_movemask_ps(reinterpret_cast<__m128>(lo)) |
                                     _mm_movemask_ps(reinterpret_cast<__m128>(hi)) << 4);
#else
        unsigned m = 0;
        for (int l = 0; l < 8; ++l) m |= (static_cast<unsigned>(c[l]) & 1u) << l;
        return m;
#endif
    }

    // Squared periodic distances from the query (broadcast) of the points at positions i, i + 1,
    // ... of the axis-major copy, one per lane; lanes from `valid` on are infinite (past a
    // leaf's or the copy's end).
    template <class V>
    static V block_distance(const float* axes, std::size_t stride, std::size_t i, const V* qv, const V* pv,
                            std::size_t valid) noexcept {
        constexpr std::size_t kLanes = sizeof(V) / sizeof(float);
        V r = {};
        #pragma GCC unroll 8
        for (int j = 0; j < DIM; ++j) {
            V x;
            std::memcpy(&x, axes + static_cast<std::size_t>(j) * stride + i, sizeof x);
            V d = abs(x - qv[j]);
            const V w = pv[j] - d;
            d = w < d ? w : d;
            r += d * d;
        }
        if (valid < kLanes) {
            V lane;
            if constexpr (kLanes == 4) lane = kLane;
            else lane = kLane8;
            r = lane < static_cast<float>(valid) ? r : V{} + kInf;
        }
        return r;
    }

    // The periodic k nearest as the union of nanoflann's Euclidean searches of the query and of
    // its images across the nearer boundary of each periodic axis, merged by index, each image
    // searched only if it can still beat the k-th distance. Every true neighbour x (best shift σ*)
    // is among the Euclidean k nearest of q + σ*. Cheaper than the walk below in one or two
    // dimensions (the pendulum's trees: 3 % fewer instructions per planning update).
    int knn_images(const float* q, int k, float eps, const float* period, uint32_t* idx, float* d2) const noexcept {
        int n = knn(q, k, eps, idx, d2);
        if (n == 0) return 0;
        // Candidate shift per periodic axis: towards the nearer boundary, with its squared gap.
        float shift[DIM];
        float gap2[DIM];
        int axes[DIM];
        int na = 0;
        for (int j = 0; j < DIM; ++j) {
            if (period[j] <= 0.0f) continue;
            const float below = q[j], above = period[j] - q[j];
            shift[na] = below < above ? period[j] : -period[j];  // image lies beyond that boundary
            const float g = below < above ? below : above;
            gap2[na] = g * g;
            axes[na] = j;
            ++na;
        }
        if (na == 0) return n;
        float img[DIM];
        uint32_t idx2[kMaxK];
        float dd2[kMaxK];
        // Every non-empty subset of periodic axes is one image.
        for (unsigned mask = 1; mask < (1u << na); ++mask) {
            float lb = 0;
            for (int m = 0; m < na; ++m)
                if (mask & (1u << m)) lb += gap2[m];
            const float worst = n < k ? std::numeric_limits<float>::max() : d2[n - 1];
            if (lb * (1.0f + eps) > worst) continue;  // this image cannot contribute
            for (int j = 0; j < DIM; ++j) img[j] = q[j];
            for (int m = 0; m < na; ++m)
                if (mask & (1u << m)) img[axes[m]] += shift[m];
            const int n2 = knn(img, k < kMaxK ? k : kMaxK, eps, idx2, dd2);
            n = merge(idx, d2, n, k, idx2, dd2, n2);
        }
        return n;
    }

    // Every point's distance, eight at a time from the axis-major copy; then the k smallest, exact
    // (no ε), in three stages:
    //   1. In a tree of more than kBoundBlocks·k blocks, the k-th smallest of the blocks' minima
    //      bounds the k-th distance from above (k blocks each hold a point at least that near),
    //      so only the blocks whose minimum is within it stay live, moved to the front of the
    //      distances (the later stages read them in a row, without an index). Otherwise all
    //      blocks are live.
    //   2. narrow() lowers the bound by bisection until at most kSlack points more than k lie
    //      within it: a block of the leaf order holds many near points at once, so the bound of
    //      stage 1 still leaves several times k candidates, and without it there are all n.
    //   3. rank_sort() orders those few by counting.
    // Stages 2 and 3 compare without branching: they branch on the data once per bisection step
    // and once per point gathered, not per comparison. The selection and sort of the candidates
    // that they replace mispredicted branches for about a third of a cart-double-pole planning
    // step (docs/RESULTS.md, "Small trees without mispredicted branches"). Many points
    // tied at the k-th distance (more than kMaxRanked within the bound) take that selection still.
    // The buffers take 32 KiB of stack (LLFQI searches on its control thread: inside its prefaulted
    // 256 KiB).
    static constexpr std::size_t kMaxCandidates = 16 * kMaxK;
    static constexpr unsigned kSlack = 8;
    static constexpr std::size_t kMaxRanked = 2 * kMaxK;
    static constexpr std::size_t kBoundBlocks = 4;
    static float key_distance(uint64_t key) noexcept { return std::bit_cast<float>(static_cast<uint32_t>(key >> 32)); }
    // A candidate is its distance's bits (ordered as the distances: both non-negative) above
    // its position, so one integer comparison orders by distance, then by position.
    static uint64_t key(const V8& dist, std::size_t block, int lane) noexcept {
        return uint64_t{std::bit_cast<uint32_t>(float{dist[lane]})} << 32 | (8 * block + static_cast<std::size_t>(lane));
    }

    // Lowers tau (an upper bound on the want-th distance, or infinite) by bisection on the bits of
    // a float, which order as the non-negative floats do, until at most kSlack points more than
    // want lie within it, or until ties allow no lower bound. Returns how many lie within the
    // final tau (fewer than want only for a NaN query). dist and block_min hold the nl live
    // blocks in a row. A step counts the points within the midpoint, a compare and an add per
    // block (the lanes summed once per step); about five steps.
    static unsigned narrow(const V8* dist, const float* block_min, std::size_t nl, unsigned want,
                           float& tau) noexcept {
        const auto count = [&](float t) noexcept {
            I8 c = {};  // minus the points within t, per lane: a comparison gives -1 where it holds
            #pragma GCC unroll 4
            for (std::size_t i = 0; i < nl; ++i) c += dist[i] <= t;
            return static_cast<unsigned>(-kd_rank::sum_lanes(c));
        };
        float lo_d = kInf;
        for (std::size_t i = 0; i < nl; ++i) lo_d = std::min(lo_d, block_min[i]);
        if (!(tau < kInf)) {  // the largest distance instead (padding lanes are infinite)
            V8 hi = {};
            for (std::size_t i = 0; i < nl; ++i) {
                const V8& r = dist[i];
                hi = r < kInf && r > hi ? r : hi;
            }
            tau = 0;
            for (int l = 0; l < 8; ++l) tau = std::max(tau, hi[l]);
        }
        unsigned within = count(tau);
        if (within < want) return within;
        // Invariant: fewer than want points lie within bits lo, at least want within hi.
        int64_t lo = int64_t{std::bit_cast<int32_t>(lo_d)} - 1, hi = std::bit_cast<int32_t>(tau);
        while (within > want + kSlack && hi - lo > 1) {
            const int64_t mid = lo + (hi - lo) / 2;
            const unsigned c = count(std::bit_cast<float>(static_cast<int32_t>(mid)));
            if (c >= want) {
                hi = mid;
                within = c;
            } else {
                lo = mid;
            }
        }
        tau = std::bit_cast<float>(static_cast<int32_t>(hi));
        return within;
    }

    // The candidates, at most kMaxRanked, sorted by kd_rank::sort (above the class).
    static void rank_sort(uint64_t* keys, std::size_t n) noexcept {
        kd_rank::sort(keys, n, std::make_index_sequence<kMaxRanked / 8>{});
    }

    int scan(const float* q, int k, const float* period, uint32_t* idx, float* d2) const noexcept {
        V8 qv[DIM], pv[DIM];
        broadcast(q, period, qv, pv);
        const std::size_t n = data_.n;
        const std::size_t blocks = (n + 7) / 8;
        V8 dist[kScanLimit / 8];
        float block_min[kScanLimit / 8];
        const float* axes = axes_.data();
        for (std::size_t b = 0; b < blocks; ++b) {
            const std::size_t i = 8 * b;
            const V8 r = block_distance(axes, axis_stride_, i, qv, pv, n - i);
            dist[b] = r;
            V8 h = __builtin_shufflevector(r, r, 4, 5, 6, 7, 0, 1, 2, 3);
            h = h < r ? h : r;
            V8 h2 = __builtin_shufflevector(h, h, 2, 3, 0, 1, 6, 7, 4, 5);
            h = h2 < h ? h2 : h;
            h2 = __builtin_shufflevector(h, h, 1, 0, 3, 2, 5, 4, 7, 6);
            h = h2 < h ? h2 : h;
            block_min[b] = h[0];
        }
        const std::size_t want = std::min(static_cast<std::size_t>(k), n);
        float tau = kInf;
        uint16_t live[kScanLimit / 8];  // live[i]: the block whose distances are now dist[i]
        std::size_t nl = 0;
        if (blocks > kBoundBlocks * want) {
            float m[kScanLimit / 8];
            std::copy(block_min, block_min + blocks, m);
            std::nth_element(m, m + want - 1, m + blocks);
            tau = m[want - 1];
            // Moving a block forward overwrites only blocks already passed (nl <= b).
            for (std::size_t b = 0; b < blocks; ++b) {
                live[nl] = static_cast<uint16_t>(b);
                dist[nl] = dist[b];
                block_min[nl] = block_min[b];
                nl += block_min[b] <= tau ? 1 : 0;
            }
        } else {
            for (std::size_t b = 0; b < blocks; ++b) live[b] = static_cast<uint16_t>(b);
            nl = blocks;
        }
        // narrow() reads dist[0, nl) and block_min[0, nl), all written above.
        // Where GCC does not inline it (the sanitizer builds) it cannot see that and warns that
        // the arrays may be uninitialised.
#if defined(__GNUC__) && !defined(__clang__)  // clang has no such warning (make fuzz builds with it)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
        const unsigned within = narrow(dist, block_min, nl, static_cast<unsigned>(want), tau);
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
        if (within >= want && within <= kMaxRanked) {
            uint64_t ranked[kMaxRanked];
            std::size_t nr = 0;
            for (std::size_t i = 0; i < nl; ++i)
                for (unsigned lanes = lane_mask(dist[i] <= tau); lanes; lanes &= lanes - 1)
                    ranked[nr++] = key(dist[i], live[i], __builtin_ctz(lanes));
            rank_sort(ranked, nr);
            for (std::size_t m = 0; m < want; ++m) {
                idx[m] = ids_[static_cast<uint32_t>(ranked[m])];
                d2[m] = key_distance(ranked[m]);
            }
            return static_cast<int>(want);
        }
        // Many points tie with the k-th distance, or a NaN query (nothing is within tau).
        uint64_t cand[kMaxCandidates];
        std::size_t nc = 0;
        for (std::size_t i = 0; i < nl; ++i) {
            if (!(block_min[i] <= tau)) continue;
            if (nc + 8 > kMaxCandidates) {  // only with many equal distances: keep the best `want`
                std::nth_element(cand, cand + want - 1, cand + nc);
                nc = want;
                tau = key_distance(cand[want - 1]);
            }
            // Only the lanes within tau, found by one vector comparison: about a quarter of them.
            for (unsigned lanes = lane_mask(dist[i] <= tau); lanes; lanes &= lanes - 1)
                cand[nc++] = key(dist[i], live[i], __builtin_ctz(lanes));
        }
        const std::size_t found = std::min(want, nc);
        if (found == 0) return 0;  // a NaN query: no distance is <= tau
        std::nth_element(cand, cand + found - 1, cand + nc);
        std::sort(cand, cand + found);
        for (std::size_t m = 0; m < found; ++m) {
            idx[m] = ids_[static_cast<uint32_t>(cand[m])];
            d2[m] = key_distance(cand[m]);
        }
        return static_cast<int>(found);
    }

    // One periodic search: the query, the current cell and its per-axis squared lower bounds.
    struct Walk {
        const float* q;
        float lo[DIM], hi[DIM];
        float axis[DIM];
        float eps1;
        KdKnnResult result;
        const float* axes;   // axis-major points: axis j of position i at axes[j * stride + i]
        std::size_t stride;
        V4 qv[DIM], pv[DIM];  // the query and the periods (infinite if not periodic), broadcast
        float root_bound = 0;       // the root cell's squared lower bound
        std::size_t examined = 0;   // points whose distance was computed (choose_search)

        // Squared periodic distance from q[j] to the interval [l, h] of axis j (0 inside it):
        // the direct way, max(l - x, x - h, 0), or around the period, P + min(l - x, x - h),
        // whichever is shorter (branch-free; an infinite period never goes around).
        float gap2(int j, float l, float h) const noexcept {
            const float below = l - q[j], above = q[j] - h;
            const float direct = std::max(std::max(below, above), 0.0f);
            const float g = std::min(direct, pv[j][0] + std::min(below, above));
            return g * g;
        }

        // lb: the cell's squared lower bound, the sum of axis[].
        void visit(const Node* node, float lb) noexcept {
            if (node->child1 == nullptr && node->child2 == nullptr) {
                // Four points at a time from the axis-major copy (a leaf's padding lanes are
                // computed and dropped).
                float worst = result.worstDist();
                const auto left = node->node_type.lr.left, right = node->node_type.lr.right;
                examined += right - left;
                for (auto i = left; i < right; i += 4) {
                    const V4 r = block_distance(axes, stride, i, qv, pv, right - i);
                    const float nearest = std::min(std::min(r[0], r[1]), std::min(r[2], r[3]));
                    if (!(nearest < worst)) continue;  // the usual case once the set is full
                    for (int m = 0; m < 4; ++m)
                        if (r[m] < worst) result.addPoint(r[m], static_cast<uint32_t>(i) + static_cast<uint32_t>(m));
                    worst = result.worstDist();
                }
                return;
            }
            // Children's cells on the split axis: child1 [lo, divlow], child2 [divhigh, hi].
            // The nearer one first, then the other if it can still hold a closer point.
            const int j = node->node_type.sub.divfeat;
            const float l = lo[j], h = hi[j], a = axis[j];
            const float low = node->node_type.sub.divlow, high = node->node_type.sub.divhigh;
            const float g1 = gap2(j, l, low), g2 = gap2(j, high, h);
            if (g1 <= g2) {
                child(node->child1, j, l, low, g1, lb - a + g1);
                child(node->child2, j, high, h, g2, lb - a + g2);
            } else {
                child(node->child2, j, high, h, g2, lb - a + g2);
                child(node->child1, j, l, low, g1, lb - a + g1);
            }
            lo[j] = l;
            hi[j] = h;
            axis[j] = a;
        }

        // Visits a child whose cell is [l, h] on axis j, at lower bound b, unless it is pruned.
        void child(const Node* c, int j, float l, float h, float g, float b) noexcept {
            if (b * eps1 > result.worstDist()) return;
            lo[j] = l;
            hi[j] = h;
            axis[j] = g;
            visit(c, b);
        }
    };

    // A walk from the root: the root's cell and its bound. period may be null (none).
    Walk start_walk(const float* q, int k, float eps, const float* period, uint32_t* idx, float* d2) const noexcept {
        Walk w{q, {}, {}, {}, 1.0f + eps, KdKnnResult(static_cast<uint32_t>(k), idx, d2), axes_.data(), axis_stride_, {}, {}};
        broadcast(q, period, w.qv, w.pv);
        for (int j = 0; j < DIM; ++j) {
            w.lo[j] = index_.root_bbox[static_cast<std::size_t>(j)].low;
            w.hi[j] = index_.root_bbox[static_cast<std::size_t>(j)].high;
            w.axis[j] = w.gap2(j, w.lo[j], w.hi[j]);
            w.root_bound += w.axis[j];
        }
        return w;
    }

    static std::vector<float> compact(const float* pts, std::size_t n, std::size_t stride, const uint32_t* rows) {
        std::vector<float> v(n * DIM);
        for (std::size_t i = 0; i < n; ++i) {
            const float* p = pts + (rows ? rows[i] : i) * stride;
            for (int d = 0; d < DIM; ++d) v[i * DIM + static_cast<std::size_t>(d)] = p[d];
        }
        return v;
    }

    // Stores the points in the order of the tree's leaves, so that a leaf is one contiguous run
    // of memory, and remembers each position's row number. nanoflann's tree holds only positions
    // (vAcc) and cells, so renumbering the points by position changes no search.
    void to_leaf_order(const uint32_t* rows) {
        auto& acc = index_.vAcc;
        ids_.resize(acc.size());
        std::vector<float> v(own_.size());
        for (std::size_t i = 0; i < acc.size(); ++i) {
            ids_[i] = rows ? rows[acc[i]] : acc[i];
            for (int d = 0; d < DIM; ++d)
                v[i * DIM + static_cast<std::size_t>(d)] = own_[acc[i] * DIM + static_cast<std::size_t>(d)];
            acc[i] = static_cast<uint32_t>(i);
        }
        own_.swap(v);
        data_.pts = own_.data();  // index_ reads the points through data_
        // The axis-major copy for the walk and the scan, padded so that a last block of eight
        // can be loaded whole.
        axis_stride_ = acc.size() + 8;
        axes_.assign(axis_stride_ * DIM, 0.0f);
        for (std::size_t i = 0; i < acc.size(); ++i)
            for (int d = 0; d < DIM; ++d)
                axes_[static_cast<std::size_t>(d) * axis_stride_ + i] = own_[i * DIM + static_cast<std::size_t>(d)];
    }

    std::vector<float> own_;
    Dataset data_;
    Index index_;
    std::vector<uint32_t> ids_;  // row number of each leaf-order position
    std::vector<float> axes_;    // the points again, axis-major (the walk and the scan)
    std::size_t axis_stride_ = 0;
    bool scan_ = false;  // choose_search's verdict
    double walk_fraction_ = -1.0;
};

}  // namespace rtdyna::learner
