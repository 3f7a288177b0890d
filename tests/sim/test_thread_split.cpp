// The rows each thread owns (sim/thread_split.hpp): every position once, in order, to the
// thread the split names, with any team; and the neighbour list built on a split is the same
// as without one.
#include <gtest/gtest.h>

#include <numeric>
#include <stdexcept>

#include "sim/neighbor_grid.hpp"
#include "sim/thread_split.hpp"

using namespace surge::sim;

namespace {
// Positions visited by each of nt threads, in the order visited.
std::vector<std::vector<std::ptrdiff_t>> visits(const ThreadSplit& s, int nt) {
    std::vector<std::vector<std::ptrdiff_t>> v(nt);
    for (int t = 0; t < nt; ++t) s.for_each(t, nt, [&](std::ptrdiff_t k) { v[t].push_back(k); });
    return v;
}
}  // namespace

TEST(ThreadSplit, PartsGiveEachThreadAShareOfEveryPart) {
    const ThreadSplit s = ThreadSplit::parts({10, 7}, 2);
    EXPECT_EQ(s.size(), 17);
    ASSERT_EQ(s.segments(), 4u);
    const auto v = visits(s, 2);
    EXPECT_EQ(v[0], (std::vector<std::ptrdiff_t>{0, 1, 2, 3, 4, 10, 11, 12}));
    EXPECT_EQ(v[1], (std::vector<std::ptrdiff_t>{5, 6, 7, 8, 9, 13, 14, 15, 16}));
}

TEST(ThreadSplit, EveryPositionOnceWithAnyTeamInTheRegion) {
    for (int team : {1, 2, 3, 5})
        for (int nt : {1, 2, 3, 4, 8}) {
            const ThreadSplit s = ThreadSplit::parts({23, 0, 9}, team);
            std::vector<int> seen(32, 0);
            for (const auto& row : visits(s, nt))
                for (std::size_t a = 0; a < row.size(); ++a) {
                    ++seen[row[a]];
                    if (a > 0) {
                        EXPECT_LT(row[a - 1], row[a]);  // in order
                    }
                }
            for (int c : seen) EXPECT_EQ(c, 1) << "team " << team << ", " << nt << " threads";
        }
}

TEST(ThreadSplit, WeightedPartsBalanceTheWeight) {
    // The first 20 positions weigh 10, the other 80 weigh 1: each of two threads gets about
    // half the weight (140), not half the positions.
    auto weight = [](std::ptrdiff_t k) { return k < 20 ? 10.0 : 1.0; };
    const ThreadSplit s = ThreadSplit::parts({100}, 2, weight);
    double w0 = 0, w1 = 0;
    s.for_each(0, 2, [&](std::ptrdiff_t k) { w0 += weight(k); });
    s.for_each(1, 2, [&](std::ptrdiff_t k) { w1 += weight(k); });
    EXPECT_EQ(w0 + w1, 280.0);
    EXPECT_NEAR(w0, 140.0, 10.0);
    // An empty part and one thread: one segment per part, all to thread 0.
    const ThreadSplit one = ThreadSplit::parts({0, 4}, 1, weight);
    EXPECT_EQ(visits(one, 1)[0], (std::vector<std::ptrdiff_t>{0, 1, 2, 3}));
}

TEST(ThreadSplit, NeighbourListOnASplitIsTheListWithout) {
    std::vector<Vec> x;
    for (int i = 0; i < 40; ++i)
        for (int j = 0; j < 25; ++j) x.push_back(Vec(0.01 * i + 0.001 * (j % 3), 0.01 * j));
    std::vector<std::uint32_t> ids(x.size()), owners;
    std::iota(ids.begin(), ids.end(), 0u);
    for (auto i : ids)
        if (i % 7 != 3) owners.push_back(i);  // some particles only serve as neighbours
    const auto m = static_cast<std::ptrdiff_t>(owners.size());
    NeighborList plain, split;
    plain.build(x, ids, owners, 0.036, 1);
    split.build(x, ids, owners, 0.036, ThreadSplit::parts({m / 3, m - m / 3}, 2));
    ASSERT_EQ(split.pairs(), plain.pairs());
    for (auto i : ids) {
        ASSERT_EQ(split.size(i), plain.size(i));
        for (auto q = plain.begin(i); q < plain.end(i); ++q)
            EXPECT_EQ(split[split.begin(i) + (q - plain.begin(i))], plain[q]);
    }
    // A split of another length is the caller's mistake, said as such.
    EXPECT_THROW(split.build(x, ids, owners, 0.036, ThreadSplit::even(m - 1, 2)), std::logic_error);
}
