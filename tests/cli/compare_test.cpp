// `surge compare`: an image smoke test within a tolerance, through the real executable: exit 0
// when the images match, 1 when they differ (or their sizes do), 2 when one cannot be read.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "cli_test_util.hpp"

#ifdef SURGE_HAVE_RENDER
#include "render/png_writer.hpp"

namespace surge::cli {
namespace {

namespace fs = std::filesystem;

// A 40 x 30 grey picture with `changed` pixels of the first row set to red.
render::Image picture(int changed, int width = 40) {
    render::Image im(width, 30);
    for (auto& v : im.rgb) v = 128;
    for (int x = 0; x < changed; ++x) {
        std::uint8_t* p = im.pixel(x, 0);
        p[0] = 255, p[1] = 0, p[2] = 0;
    }
    return im;
}

TEST(Compare, MatchDifferAndUnreadable) {
    const auto dir = test::fresh_dir();
    render::write_png((dir / "ref.png").string(), picture(0));
    render::write_png((dir / "same.png").string(), picture(0));
    render::write_png((dir / "two.png").string(), picture(2));   // 2 of 1200: 0.17 %
    render::write_png((dir / "ten.png").string(), picture(10));  // 0.83 %
    render::write_png((dir / "wide.png").string(), picture(0, 42));
    auto r = test::run_surge("compare same.png ref.png", dir);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("0 pixels (0 %) differ"));
    // A pipe in a picture's place is refused, not read (it would wait for a writer forever),
    // and a --diff that cannot be created is said before the comparison.
    ASSERT_EQ(::mkfifo((dir / "pipe.png").c_str(), 0644), 0);
    r = test::run_surge("compare same.png pipe.png", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("pipe.png: not a regular file"));
    r = test::run_surge("compare same.png ref.png --diff /proc/surge_diff.png", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("--diff /proc/surge_diff.png: cannot be created"));
    EXPECT_THAT(r.output, Not(HasSubstr("match")));
    r = test::run_surge("compare two.png ref.png", dir);  // within the default 0.2 %
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("2 pixels"));
    r = test::run_surge("compare ten.png ref.png --diff diff.png", dir);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_THAT(r.output, HasSubstr("10 pixels"));
    EXPECT_THAT(r.output, HasSubstr("differ\n"));
    // The difference picture: red where beyond the tolerance, the reference in grey elsewhere.
    const render::Image diff = render::read_png((dir / "diff.png").string());
    ASSERT_EQ(diff.width, 40);
    EXPECT_EQ(diff.pixel(5, 0)[0], 255);
    EXPECT_EQ(diff.pixel(5, 0)[1], 0);
    EXPECT_EQ(diff.pixel(20, 10)[0], diff.pixel(20, 10)[1]);
    // Amber where a pixel differs within the tolerance: one grey pixel a little lighter.
    render::Image near = picture(0);
    near.pixel(30, 20)[1] = 138;  // 10 < the default 24 per channel
    render::write_png((dir / "near.png").string(), near);
    r = test::run_surge("compare near.png ref.png --diff near_diff.png", dir);
    EXPECT_EQ(r.code, 0) << r.output;
    const render::Image amber = render::read_png((dir / "near_diff.png").string());
    EXPECT_EQ(amber.pixel(30, 20)[0], 255);
    EXPECT_EQ(amber.pixel(30, 20)[1], 200);
    EXPECT_EQ(amber.pixel(30, 20)[2], 0);
    EXPECT_EQ(amber.pixel(31, 20)[0], amber.pixel(31, 20)[1]);  // the reference's grey beside it
    // Looser tolerances let it pass: a larger share, or a channel difference up to 255.
    EXPECT_EQ(test::run_surge("compare ten.png ref.png --max-fraction 0.01", dir).code, 0);
    EXPECT_EQ(test::run_surge("compare ten.png ref.png --per-pixel 255", dir).code, 0);
    r = test::run_surge("compare wide.png ref.png", dir);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_THAT(r.output, HasSubstr("is 42x30"));
    // Two sizes give no difference image, and a --diff there from before is said to be older.
    r = test::run_surge("compare wide.png ref.png --diff diff.png", dir);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_THAT(r.output,
                HasSubstr("no difference image for pictures of two sizes: diff.png is not "
                          "written (what is there is older)"));
    r = test::run_surge("compare missing.png ref.png", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("missing.png"));
    EXPECT_EQ(test::run_surge("compare ten.png ref.png --max-fraction 2", dir).code, 2);
    // NaN fails every comparison, so a plain range check would pass it; it is refused by
    // name. And --diff never overwrites an input.
    r = test::run_surge("compare ten.png ref.png --max-fraction nan", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("--max-fraction: 'nan': expected a fraction from 0 to 1"));
    const std::string ten = test::slurp(dir / "ten.png");
    r = test::run_surge("compare ten.png ref.png --diff ./ten.png", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("is one of the images compared"));
    EXPECT_EQ(test::slurp(dir / "ten.png"), ten);
    // --diff checked before the comparison: nowhere to write it, a folder, an empty path, or
    // a file that is not a PNG (it is not written over).
    test::write_text(dir / "notes.txt", "mine\n");
    fs::create_directories(dir / "folder");
    fs::create_symlink("loop.png", dir / "loop.png");
    fs::create_symlink("/nonexistent/q.png", dir / "nowhere.png");
    const std::string long_name = std::string(300, 'b') + ".png";
    const struct {
        const char* diff;
        const char* said;
    } bad_diffs[] = {{"no/such/dir/d.png", "its folder no/such/dir does not exist"},
                     {"folder", "is a folder"},
                     {"''", "expected the path of the PNG to write"},
                     {"notes.txt", "exists and is not a PNG: not written over"},
                     {"loop.png", "a symbolic link to loop.png, which does not exist (or loops)"},
                     {"nowhere.png", "a symbolic link to /nonexistent/q.png"},
                     {long_name.c_str(), "its name is 304 bytes long; expected at most 255"}};
    for (const auto& b : bad_diffs) {
        r = test::run_surge(std::string("compare ten.png ref.png --diff ") + b.diff, dir);
        EXPECT_EQ(r.code, 2) << b.diff << ": " << r.output;
        EXPECT_THAT(r.output, HasSubstr(b.said));
        EXPECT_THAT(r.output, Not(HasSubstr(": match"))) << "compared first: " << r.output;
    }
    EXPECT_EQ(test::slurp(dir / "notes.txt"), "mine\n");
    // What cannot be read says why, not libpng's "Read Error" alone.
    {
        const std::string whole = test::slurp(dir / "ten.png");
        test::write_text(dir / "cut.png", whole.substr(0, whole.size() / 2));
    }
    for (const auto& [input, said] :
         {std::pair<const char*, const char*>{"notes.txt", "not a PNG file"},
          {"folder", "a folder, not a PNG file"},
          {"cut.png", "its image data is truncated or damaged"}}) {
        r = test::run_surge(std::string("compare ") + input + " ref.png", dir);
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_THAT(r.output, HasSubstr(said));
        EXPECT_THAT(r.output, Not(HasSubstr(std::string(input) + ": Read Error")));
    }
    r = test::run_surge("compare ten.png ref.png --per-pixel abc", dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr("'abc': expected a whole number from 0 to 255"));
}

}  // namespace
}  // namespace surge::cli
#endif
