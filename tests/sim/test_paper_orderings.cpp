// The paper's orderings between its debris cases (sim/paper_orderings.hpp) on figures made up
// here: each ordering held and broken, a tie, and runs missing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/paper_orderings.hpp"

using ::testing::HasSubstr;

using namespace surge::sim;

namespace {
OrderingFigures fig(double peak, double rise, double share) {
    OrderingFigures f;
    f.peak_N = peak;
    f.rise_s = rise;
    f.front_share = share;
    return f;
}

// The paper's picture: 80 > 20 > 100, short rises with floor friction, the front full of
// bodies with both models, the original model at 21 N.
std::map<std::string, OrderingFigures> as_the_paper() {
    return {{"debris_surge", fig(30, 0.1, 0.4)},     {"debris_original", fig(21, 2.0, 0.1)},
            {"debris_collision", fig(20, 1.5, 0.2)}, {"debris_floor_friction", fig(25, 0.3, 0.3)},
            {"debris_20", fig(26, 1.0, 0.0)},        {"debris_100", fig(22, 0.5, 0.1)}};
}
}  // namespace

TEST(PaperOrderings, AllHoldOnThePapersPicture) {
    const auto v = paper_orderings(as_the_paper());
    ASSERT_EQ(v.size(), 4u);
    for (const auto& o : v) {
        EXPECT_TRUE(o.judged) << o.claim;
        EXPECT_TRUE(o.holds) << o.claim << ": " << o.ours;
    }
    EXPECT_EQ(v[0].ours, "80 bodies 30 N, 20 bodies 26 N, 100 bodies 22 N: 80 > 20 > 100");
    EXPECT_EQ(v[1].ours,
              "with floor friction: both 0.1 s, f_fric 0.3 s; without: none 2 s, f_col 1.5 s");
}

TEST(PaperOrderings, EachBrokenOnItsOwn) {
    {  // 100 above 20
        auto r = as_the_paper();
        r["debris_100"].peak_N = 28;
        const auto v = paper_orderings(r);
        EXPECT_FALSE(v[0].holds);
        EXPECT_THAT(v[0].ours, HasSubstr(": 80 > 100 > 20"));
        EXPECT_TRUE(v[1].holds && v[2].holds && v[3].holds);
    }
    {  // one model with floor friction rises slower than one without
        auto r = as_the_paper();
        r["debris_floor_friction"].rise_s = 1.6;
        EXPECT_FALSE(paper_orderings(r)[1].holds);
    }
    {  // a tie for the front share is not "highest"; no bodies in front with any model neither
        auto r = as_the_paper();
        r["debris_floor_friction"].front_share = 0.4;
        EXPECT_FALSE(paper_orderings(r)[2].holds);
        for (auto& [name, f] : r) f.front_share = 0;
        EXPECT_FALSE(paper_orderings(r)[2].holds);
    }
    {  // 30 % of 20 N: 26 N is near, 26.5 N is not
        auto r = as_the_paper();
        r["debris_original"].peak_N = 26;
        EXPECT_TRUE(paper_orderings(r)[3].holds);
        r["debris_original"].peak_N = 26.5;
        EXPECT_FALSE(paper_orderings(r)[3].holds);
    }
    {  // equal peaks: not an ordering, shown as such
        auto r = as_the_paper();
        r["debris_20"].peak_N = 30;
        const auto v = paper_orderings(r);
        EXPECT_FALSE(v[0].holds);
        EXPECT_THAT(v[0].ours, HasSubstr(": 80 = 20 > 100"));
    }
}

TEST(PaperOrderings, MissingRunsAreNotJudged) {
    const auto none = paper_orderings({});
    ASSERT_EQ(none.size(), 4u);
    for (const auto& o : none) EXPECT_FALSE(o.judged) << o.claim;
    EXPECT_EQ(none[0].ours, "no figure from debris_surge, debris_20 or debris_100");
    // The rise needs one run of each group, not all four; a run with no figure (NaN: no
    // impact) counts as missing.
    auto r = as_the_paper();
    r.erase("debris_collision");
    r["debris_surge"].rise_s = std::numeric_limits<double>::quiet_NaN();
    const auto v = paper_orderings(r);
    EXPECT_TRUE(v[1].judged);
    EXPECT_EQ(v[1].ours, "with floor friction: f_fric 0.3 s; without: none 2 s");
    r.erase("debris_original");
    EXPECT_FALSE(paper_orderings(r)[1].judged);
    EXPECT_EQ(paper_orderings(r)[1].ours, "no figure from debris_original or debris_collision");
    // Other cases' names change nothing.
    r["my_50"] = fig(1000, 0, 1);
    EXPECT_TRUE(paper_orderings(r)[0].holds);
}

TEST(PaperOrderings, FiguresFromASummarysValues) {
    const OrderingFigures none = ordering_figures(-1, 0, -1, 0);  // never reached the wall
    EXPECT_TRUE(std::isnan(none.peak_N) && std::isnan(none.rise_s) && std::isnan(none.front_share));
    const OrderingFigures f = ordering_figures(2.78, 30.8, -1, 0.0);  // no rise found
    EXPECT_EQ(f.peak_N, 30.8);
    EXPECT_TRUE(std::isnan(f.rise_s));
    EXPECT_EQ(f.front_share, 0.0);
    EXPECT_EQ(ordering_figures(0.0, 5, 0.1, 0.2).rise_s, 0.1);  // an impact at t = 0 counts
}
