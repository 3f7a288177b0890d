// base64 against the test vectors of RFC 4648 section 10; the CSV helpers against hand-worked
// tables.
#include <gtest/gtest.h>

#include <cmath>

#include "cli/base64.hpp"
#include "cli/csv_table.hpp"
#include "cli_test_util.hpp"

namespace surge::cli {
namespace {

TEST(Base64, Rfc4648Vectors) {
    EXPECT_EQ(base64_encode(""), "");
    EXPECT_EQ(base64_encode("f"), "Zg==");
    EXPECT_EQ(base64_encode("fo"), "Zm8=");
    EXPECT_EQ(base64_encode("foo"), "Zm9v");
    EXPECT_EQ(base64_encode("foob"), "Zm9vYg==");
    EXPECT_EQ(base64_encode("fooba"), "Zm9vYmE=");
    EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
}

TEST(Base64, HighBytesUseTheWholeAlphabet) {
    // 0xFB 0xFF 0xBF -> 111110 111111 111110 111111 -> '+', '/', '+', '/'.
    EXPECT_EQ(base64_encode(std::string("\xfb\xff\xbf", 3)), "+/+/");
    EXPECT_EQ(base64_encode(std::string("\x00\x00", 2)), "AAA=");
}

TEST(Csv, ReadsHeaderCommentsAndEmptyCells) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "t.csv", "# source: somewhere\nT,Z\n0.5,1\n1.5,\n\n2.5,3e-1\n");
    const CsvTable t = read_csv((dir / "t.csv").string());
    ASSERT_EQ(t.names, (std::vector<std::string>{"T", "Z"}));
    ASSERT_EQ(t.rows(), 3u);
    EXPECT_DOUBLE_EQ((*t.column("T"))[2], 2.5);
    EXPECT_TRUE(std::isnan((*t.column("Z"))[1]));
    EXPECT_DOUBLE_EQ((*t.column("Z"))[2], 0.3);
    EXPECT_EQ(t.column("missing"), nullptr);
}

TEST(Csv, BadCellNamesFileAndLine) {
    const auto dir = test::fresh_dir();
    test::write_text(dir / "bad.csv", "a,b\n1,2\n3,x\n");
    try {
        read_csv((dir / "bad.csv").string());
        FAIL() << "expected an error";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(std::string(e.what()), HasSubstr("bad.csv:3")) << e.what();
    }
}

TEST(Csv, InterpolatesInsideAndRefusesToExtrapolate) {
    const std::vector<double> x = {0.0, 1.0, 3.0}, y = {0.0, 2.0, 6.0};
    EXPECT_DOUBLE_EQ(interpolate(x, y, 0.5), 1.0);
    EXPECT_DOUBLE_EQ(interpolate(x, y, 2.0), 4.0);
    EXPECT_DOUBLE_EQ(interpolate(x, y, 3.0), 6.0);
    EXPECT_TRUE(std::isnan(interpolate(x, y, 3.5)));
    EXPECT_TRUE(std::isnan(interpolate(x, y, -0.1)));
    EXPECT_DOUBLE_EQ(mean_from(x, y, 1.0), 4.0);
}

}  // namespace
}  // namespace surge::cli
