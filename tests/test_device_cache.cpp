// The LRU cache of device-resident data (host/device/device_cache.hpp), with plain host
// values: the eviction order, the byte bound and the statistics, by hand-counted cases.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "device/device_cache.hpp"

using cadmate::DeviceCache;

namespace {
std::shared_ptr<const int> val(int v) { return std::make_shared<const int>(v); }
}  // namespace

TEST(DeviceCache, EvictsTheLeastRecentlyUsedToStayUnderTheBound) {
    DeviceCache<int> c(100);
    c.insert("a", val(1), 40);
    c.insert("b", val(2), 40);
    ASSERT_TRUE(c.find("a"));  // a is now the most recent
    c.insert("c", val(3), 40);  // 120 > 100: b goes
    EXPECT_TRUE(c.contains("a"));
    EXPECT_FALSE(c.contains("b"));
    EXPECT_TRUE(c.contains("c"));
    EXPECT_EQ(c.bytes(), 80u);
    EXPECT_EQ(c.evictions(), 1u);
    c.insert("d", val(4), 100);  // needs the whole bound: a and c go
    EXPECT_EQ(c.size(), 1u);
    EXPECT_EQ(c.bytes(), 100u);
    EXPECT_EQ(*c.find("d"), 4);
}

TEST(DeviceCache, OversizedEntryIsReturnedButNotKept) {
    DeviceCache<int> c(10);
    c.insert("small", val(1), 5);
    auto big = c.insert("big", val(2), 11);
    ASSERT_TRUE(big);
    EXPECT_EQ(*big, 2);
    EXPECT_FALSE(c.contains("big"));
    EXPECT_TRUE(c.contains("small"));  // nothing was evicted for it
}

TEST(DeviceCache, ReplacingAKeyCountsItsBytesOnce) {
    DeviceCache<int> c(100);
    c.insert("a", val(1), 30);
    c.insert("a", val(2), 50);
    EXPECT_EQ(c.size(), 1u);
    EXPECT_EQ(c.bytes(), 50u);
    EXPECT_EQ(*c.find("a"), 2);
}

TEST(DeviceCache, GetOrMakeMakesOnceAndCountsHitsAndMisses) {
    DeviceCache<int> c(100);
    int made = 0;
    auto make = [&] {
        ++made;
        return std::make_pair(val(7), size_t(10));
    };
    EXPECT_EQ(*c.get_or_make("k", make), 7);
    EXPECT_EQ(*c.get_or_make("k", make), 7);
    EXPECT_EQ(made, 1);
    EXPECT_EQ(c.misses(), 1u);
    EXPECT_EQ(c.hits(), 1u);
}

TEST(DeviceCache, EvictedEntryStaysAliveWhileHeld) {
    DeviceCache<int> c(10);
    auto held = c.insert("a", val(5), 10);
    c.insert("b", val(6), 10);  // evicts a from the cache
    EXPECT_FALSE(c.contains("a"));
    EXPECT_EQ(*held, 5);  // the batch holding it still reads it
}
