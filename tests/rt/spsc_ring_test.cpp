#include <atomic>
#include <cstdint>
#include <thread>

#include "rt/spsc_ring.hpp"

#include <CppUTest/TestHarness.h>

using rtdyna::rt::SpscRing;

TEST_GROUP(SpscRing){};

TEST(SpscRing, reports_empty_then_full_at_exactly_its_capacity) {
    SpscRing<int, 8> r;
    CHECK_EQUAL(8u, r.capacity());
    int out = -1;
    CHECK_FALSE(r.try_pop(out));
    CHECK_EQUAL(-1, out);
    for (int i = 0; i < 8; ++i) CHECK(r.try_push(i));
    CHECK_EQUAL(8u, r.size());
    CHECK_FALSE(r.try_push(99));
    CHECK(r.try_pop(out));
    CHECK_EQUAL(0, out);
    CHECK(r.try_push(8));  // one slot freed, one slot usable
    CHECK_FALSE(r.try_push(9));
}

TEST(SpscRing, keeps_fifo_order_across_many_wrap_arounds) {
    SpscRing<uint32_t, 4> r;
    uint32_t next_in = 0, next_out = 0;
    for (int round = 0; round < 1000; ++round) {
        const int n = 1 + round % 4;
        for (int i = 0; i < n; ++i) CHECK(r.try_push(next_in++));
        for (int i = 0; i < n; ++i) {
            uint32_t v;
            CHECK(r.try_pop(v));
            CHECK_EQUAL(next_out, v);
            ++next_out;
        }
        CHECK_EQUAL(0u, r.size());
    }
}

TEST(SpscRing, places_head_and_tail_on_separate_cache_lines) {
    // The ring's first two members are the consumer's and the producer's lines.
    CHECK(sizeof(SpscRing<char, 2>) >= 3 * rtdyna::rt::kCacheLine);
    CHECK_EQUAL(rtdyna::rt::kCacheLine, alignof(SpscRing<char, 2>));
}

namespace {
struct Item {
    uint64_t seq;
    uint64_t check;  // derived from seq: a torn or stale slot shows up as a mismatch
};
}  // namespace

TEST(SpscRing, two_threads_pass_millions_of_items_in_order_without_loss) {
    // Millions under SAN=thread too: TSan checks every one of these handoffs (about 1 s there).
    const uint64_t n = 2000000;
    static SpscRing<Item, 1024> ring;  // static: 16 KiB is fine on the stack, but keep it off anyway
    std::atomic<bool> ok{true};
    std::thread consumer([&] {
        uint64_t expect = 0;
        Item it;
        while (expect < n) {
            if (!ring.try_pop(it)) {
                std::this_thread::yield();  // the machine may have fewer free cores than threads
                continue;
            }
            if (it.seq != expect || it.check != ~it.seq * 3u) ok = false;
            ++expect;
        }
    });
    for (uint64_t i = 0; i < n;) {
        if (ring.try_push(Item{i, ~i * 3u})) ++i;
        else std::this_thread::yield();
    }
    consumer.join();
    CHECK(ok.load());
    CHECK_EQUAL(0u, ring.size());
}
