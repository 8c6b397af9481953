#pragma once
// k-nearest-neighbour search for the LWR model: a nanoflann 1.4.3 kd-tree with a compile-time
// dimension (DIM = dim S + dim A: 3, 6, 7, 5 for the four tasks; with DIM = -1 every query would
// allocate), over the float input rows of a TransitionStore, plus periodic distance on angles.
//
// Periodic distance. A custom nanoflann metric cannot do it: the search prunes a subtree with the
// per-axis distance to the splitting plane, and a wrapped plane distance is not a lower bound on
// the wrapped distance to the points behind the plane, so neighbours across ±π would be lost.
// Instead we search images of the query. With the query wrapped into the period, the periodic
// distance is min over shifts σ ∈ {0, ±P} per periodic axis of the Euclidean distance from q + σ.
// Every true k-nearest neighbour x (best shift σ*) is among the Euclidean k nearest of q + σ*
// (anything closer to q + σ* is also periodically closer to q than x), so the union of the
// per-image results, merged by index with the smaller distance, gives the periodic k nearest.
// Only images that can beat the current k-th distance are searched: the image across the nearer
// boundary, when the query lies within the k-th distance of it. Usually that is no extra search.
//
// Thread-safety: a built tree is immutable and its queries are const (clean under TSan from many
// threads); building allocates and must happen before the tree is shared (LwrModel does that).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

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

template <int DIM>
class KdTree {
public:
    static_assert(DIM > 0, "compile-time dimension only: DIM = -1 allocates per query");
    using Dataset = KdDataset<DIM>;
    using Index = nanoflann::KDTreeSingleIndexAdaptor<KdL2<DIM>, Dataset, DIM, uint32_t>;

    // Builds the tree over rows [0, n) of `stride` floats (rows rows[0 .. n) when a row list is
    // given), whose first DIM floats are the coordinates, copied into the tree. Allocates; not for
    // the real-time path. Indices returned by the searches are point indices (positions in
    // `rows` when given).
    KdTree(const float* pts, std::size_t n, std::size_t stride, std::size_t leaf_size = 12,
           const uint32_t* rows = nullptr)
        : own_(compact(pts, n, stride, rows)), data_{own_.data(), n},
          index_(DIM, data_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size)) {}
    KdTree(const KdTree&) = delete;
    KdTree& operator=(const KdTree&) = delete;

    std::size_t size() const noexcept { return data_.n; }

    // Euclidean k nearest of q (sorted ascending, squared distances). eps: approximate search,
    // every reported distance² is within (1 + eps) of the true one (nanoflann prunes on squared
    // distances). Returns the number found (< k only if the tree holds fewer points).
    // Any thread; allocation-free; const.
    int knn(const float* q, int k, float eps, uint32_t* idx, float* d2) const noexcept {
        if (data_.n == 0 || k <= 0) return 0;
        KdKnnResult rs(static_cast<uint32_t>(k), idx, d2);
        index_.findNeighbors(rs, q, nanoflann::SearchParams(32, eps, true));
        return static_cast<int>(rs.size());
    }

    // Periodic k nearest (see the header comment). period[j] > 0 marks a periodic axis whose
    // coordinates lie in [0, period[j]) (the store's wrapped, scaled angles); q must be too.
    // Returns the number found; idx/d2 sorted by the periodic distance.
    int knn_periodic(const float* q, int k, float eps, const float* period, uint32_t* idx, float* d2) const noexcept {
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
        // Every non-empty subset of periodic axes is one image (at most 2^2 - 1 = 3 for our tasks).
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

    static constexpr int kMaxK = 64;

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

private:
    static std::vector<float> compact(const float* pts, std::size_t n, std::size_t stride, const uint32_t* rows) {
        std::vector<float> v(n * DIM);
        for (std::size_t i = 0; i < n; ++i) {
            const float* p = pts + (rows ? rows[i] : i) * stride;
            for (int d = 0; d < DIM; ++d) v[i * DIM + static_cast<std::size_t>(d)] = p[d];
        }
        return v;
    }
    std::vector<float> own_;
    Dataset data_;
    Index index_;
};

}  // namespace rtdyna::learner
