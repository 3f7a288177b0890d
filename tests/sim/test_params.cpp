// The parameter table drives loader, --set, docs and messages: check each of those paths.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "sim/params.hpp"

using ::testing::HasSubstr;

using namespace surge::sim;

TEST(Params, DocsPageIsCurrent) {
    std::ifstream f(std::string(SURGE_SOURCE_DIR) + "/docs/parameters.md");
    ASSERT_TRUE(f) << "docs/parameters.md missing";
    std::stringstream ss;
    ss << f.rdbuf();
    EXPECT_EQ(ss.str(), parameters_markdown())
        << "docs/parameters.md is stale: regenerate with `build/cli/surge params > "
           "docs/parameters.md`";
}

TEST(Params, EveryDefaultPassesItsOwnCheck) {
    for (const auto& s : parameter_table()) {
        if (s.default_value.empty()) continue;
        const ParamValue v = parse_value(s, s.default_value, "table");
        EXPECT_EQ(check_value(s, v), "") << s.key;
    }
}

TEST(Params, SetRejectsUnknownWrongTypeAndOutOfRange) {
    Params p;
    try {
        p.set("mps.re_pdn", 3.0, "case.toml");
        FAIL();
    } catch (const ParamError& e) {
        EXPECT_THAT(std::string(e.what()), HasSubstr("case.toml"));
        EXPECT_THAT(std::string(e.what()), HasSubstr("mps.re_pdn"));
    }
    EXPECT_THROW(p.set("particles.l0", std::string("big"), "x"), ParamError);
    EXPECT_THROW(p.set("particles.l0", -1.0, "x"), ParamError);
    EXPECT_THROW(p.set("particles.l0", 0.0, "x"), ParamError);  // exclusive minimum
    EXPECT_THROW(p.set("ppe.preconditioner", std::string("amg"), "x"), ParamError);
    p.set("particles.l0", std::int64_t{1}, "x");  // integers are fine for reals
    EXPECT_DOUBLE_EQ(p.real("particles.l0"), 1.0);
}

TEST(Params, ParseValueForSet) {
    const ParamSpec* s = find_param("time.end");
    ASSERT_TRUE(s);
    EXPECT_DOUBLE_EQ(std::get<double>(parse_value(*s, "2.5", "--set")), 2.5);
    EXPECT_THROW(parse_value(*s, "2.5s", "--set"), ParamError);
    const ParamSpec* b = find_param("output.vtp");
    EXPECT_TRUE(std::get<bool>(parse_value(*b, "true", "--set")));
    EXPECT_THROW(parse_value(*b, "yes please", "--set"), ParamError);
    // 1/0 and on/off are taken too, and the error for anything else says so.
    EXPECT_TRUE(std::get<bool>(parse_value(*b, "1", "--set")));
    EXPECT_TRUE(std::get<bool>(parse_value(*b, "on", "--set")));
    EXPECT_FALSE(std::get<bool>(parse_value(*b, "0", "--set")));
    EXPECT_FALSE(std::get<bool>(parse_value(*b, "off", "--set")));
    try {
        parse_value(*b, "yes", "--set");
        ADD_FAILURE() << "'yes' was taken";
    } catch (const ParamError& e) {
        EXPECT_STREQ(e.what(),
                     "--set: output.vtp = 'yes': expected true or false (or 1/0, on/off)");
    }
}
