#include <cstdint>
#include <cstring>
#include <utility>

#include "rt/huge_pages.hpp"

#include <CppUTest/TestHarness.h>

using rtdyna::rt::HugePageBuffer;

TEST_GROUP(HugePageBuffer){};

TEST(HugePageBuffer, starts_zeroed_on_a_two_mebibyte_boundary_and_holds_every_byte_asked_for) {
    const std::size_t bytes = 5 * HugePageBuffer::kHugePage + 12345;  // not a multiple of 2 MiB
    HugePageBuffer b(bytes);
    CHECK(b.data() != nullptr);
    CHECK_EQUAL(bytes, b.size());
    CHECK_EQUAL(0u, reinterpret_cast<std::uintptr_t>(b.data()) % HugePageBuffer::kHugePage);
    auto* p = static_cast<unsigned char*>(b.data());
    std::size_t nonzero = 0;
    for (std::size_t i = 0; i < bytes; i += 4096) nonzero += p[i] != 0;
    nonzero += p[bytes - 1] != 0;
    CHECK_EQUAL(0u, nonzero);
    std::memset(p, 0xA5, bytes);  // every byte is writable (a short mapping would fault here)
    CHECK_EQUAL(0xA5, p[bytes - 1]);
}

TEST(HugePageBuffer, less_than_a_huge_page_is_mapped_as_asked_without_the_hint) {
    HugePageBuffer b(10000);
    CHECK(b.data() != nullptr);
    CHECK_EQUAL(10000u, b.size());
    CHECK_FALSE(b.huge_advised());
    auto* p = static_cast<unsigned char*>(b.data());
    CHECK_EQUAL(0, p[0] | p[9999]);
    std::memset(p, 1, 10000);
    CHECK_EQUAL(1, p[9999]);
}

TEST(HugePageBuffer, a_move_hands_the_mapping_over_and_leaves_the_source_empty) {
    HugePageBuffer a(4096);
    void* p = a.data();
    static_cast<char*>(p)[0] = 7;
    HugePageBuffer b(std::move(a));
    POINTERS_EQUAL(nullptr, a.data());
    CHECK_EQUAL(0u, a.size());
    POINTERS_EQUAL(p, b.data());
    CHECK_EQUAL(7, static_cast<char*>(b.data())[0]);
    HugePageBuffer c(8192);
    c = std::move(b);  // c's own mapping is released, b's taken over
    POINTERS_EQUAL(p, c.data());
    POINTERS_EQUAL(nullptr, b.data());
}

TEST(HugePageBuffer, an_empty_request_maps_nothing) {
    HugePageBuffer b(0);
    POINTERS_EQUAL(nullptr, b.data());
    CHECK_EQUAL(0u, b.size());
    CHECK_FALSE(b.huge_advised());
}
