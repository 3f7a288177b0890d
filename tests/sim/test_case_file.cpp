// Bad input must get a clear error naming the file, the key and what was expected.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/case_file.hpp"
#include "tests/sim/test_dir.hpp"

using ::testing::HasSubstr;
using ::testing::Not;

namespace fs = std::filesystem;
using namespace surge::sim;

namespace {

const char* kGood = R"(
[particles]
l0 = 0.01
[flume]
length = 1.0
height = 0.5
[[fluid_block]]
shape = "rect"
x0 = 0.0
x1 = 0.3
y1 = 0.2
)";

fs::path write_case(const std::string& name, const std::string& text) {
    const fs::path dir = surge::test::test_dir(name);
    std::ofstream(dir / "case.toml") << text;
    return dir;
}

// Loads and returns the error text ("" when it loaded).
std::string error_of(const std::string& name, const std::string& text,
                     const std::vector<std::string>& sets = {}) {
    try {
        load_case(write_case(name, text).string(), sets);
        return "";
    } catch (const CaseError& e) {
        return e.what();
    }
}

void expect_mentions(const std::string& err, std::initializer_list<const char*> words) {
    ASSERT_FALSE(err.empty()) << "expected an error";
    for (const char* w : words) EXPECT_THAT(err, HasSubstr(w)) << err << " lacks " << w;
}

}  // namespace

TEST(CaseFile, GoodCaseLoadsWithDefaults) {
    const Case c = load_case(write_case("good", kGood).string());
    EXPECT_EQ(c.name, "good");
    EXPECT_DOUBLE_EQ(c.params.real("particles.l0"), 0.01);
    EXPECT_DOUBLE_EQ(c.params.real("mps.re_pnd"), 3.1);
    ASSERT_EQ(c.fluid.size(), 1u);
    EXPECT_DOUBLE_EQ(c.fluid[0].y1, 0.2);
}

// The folder gives the name however it is written: "x/.", "x/./", "x/case.toml" and, from
// inside it, "." and "case.toml" (these had named the run "case", so two such cases shared
// out/case/).
TEST(CaseFile, FolderNameHoweverThePathIsWritten) {
    const fs::path dir = write_case("spelled", kGood);
    fs::create_directories(dir / "sub");
    for (const fs::path& p : {dir / ".", dir / "./", dir / "case.toml", dir / "sub" / ".."})
        EXPECT_EQ(load_case(p.string()).name, "spelled") << p;
    const fs::path here = fs::current_path();
    fs::current_path(dir);
    const std::string dot = load_case(".").name, bare = load_case("case.toml").name;
    fs::current_path(here);
    EXPECT_EQ(dot, "spelled");
    EXPECT_EQ(bare, "spelled");
}

TEST(CaseFile, MisspeltKeyNamesFileAndKey) {
    const std::string err = error_of("misspelt", std::string(kGood) + "[mps]\nre_pdn = 3.1\n");
    expect_mentions(err, {"case.toml", "mps.re_pdn", "unknown"});
}

// A key of a block is named at its own line (kGood's block starts at line 7, its keys follow),
// a missing one at the block's.
TEST(CaseFile, ABlocksKeyIsNamedAtItsOwnLine) {
    std::string text = kGood;
    text.replace(text.find("x1 = 0.3"), 8, "xl = 0.3");  // line 10
    expect_mentions(error_of("block_key_line", text),
                    {"case.toml:10: [[fluid_block]] #1: unknown parameter 'fluid_block[].xl'"});
    text = kGood;
    text.replace(text.find("x0 = 0.0"), 8, "x0 = \"zero\"");  // line 9, of the wrong type
    expect_mentions(error_of("block_value_line", text), {"case.toml:9: [[fluid_block]] #1"});
}

// Too few layers behind the walls for the kernel radius (1 wall layer, no dummies, at 3.1 l0)
// is refused, naming the keys and the least number; 3 + 0 passes (biased, documented).
TEST(CaseFile, TooFewLayersBehindTheWallsAreRefused) {
    expect_mentions(error_of("few_layers", kGood, {"flume.wall_layers=1", "flume.dummy_layers=0"}),
                    {"--set", "flume.wall_layers + flume.dummy_layers = 1", "at least 3"});
    EXPECT_EQ(error_of("enough_layers", kGood, {"flume.wall_layers=3", "flume.dummy_layers=0"}),
              "");
    expect_mentions(error_of("few_layers_re", kGood,
                             {"flume.wall_layers=2", "flume.dummy_layers=1", "mps.re_pnd=4.0"}),
                    {"at least 4", "4 l0"});
}

// TOML puts a key after [case] into [case]: 'extends' there is said to go first.
TEST(CaseFile, ExtendsAfterATableSaysWhereItGoes) {
    write_case("extends_base", kGood);
    expect_mentions(
        error_of("extends_late",
                 "[case]\ndescription = \"x\"\n"
                 "extends = \"../extends_base\"\n"),
        {"case.toml:3", "case.extends", "'extends' is a top-level key", "before any [table]"});
}

TEST(CaseFile, KeyInWrongSectionSuggestsTheRightOne) {
    const std::string err = error_of("section", std::string(kGood) + "[ppe]\nbeta = 0.9\n");
    expect_mentions(err, {"ppe.beta", "mps.beta"});
}

TEST(CaseFile, WrongTypeAndOutOfRange) {
    expect_mentions(error_of("type", std::string(kGood) + "[time]\nend = \"long\"\n"),
                    {"time.end", "expected a number", "found the string \"long\""});
    expect_mentions(error_of("type_int", std::string(kGood) + "[bodies]\ncount = 2.5\n"),
                    {"bodies.count: expected an integer, found the number 2.5"});
    expect_mentions(error_of("type_flag", std::string(kGood) + "[render]\nvideo = [1]\n"),
                    {"render.video: expected true or false, found an array"});
    expect_mentions(error_of("range", std::string(kGood) + "[mps]\nbeta = 1.5\n"),
                    {"mps.beta", "1.5", "expected a value in"});
    // A width or a thickness that makes the load overflow (1e300 m: inf N, then NaN).
    expect_mentions(error_of("width", kGood, {"load.width=1e300"}), {"load.width", "(0, 100]"});
    expect_mentions(error_of("thick", kGood, {"physics.thickness=1e300"}),
                    {"physics.thickness", "(0, 100]"});
    expect_mentions(error_of("choice", std::string(kGood) + "[ppe]\npreconditioner = \"amg\"\n"),
                    {"ppe.preconditioner", "jacobi"});
    // Springs of 0 let bodies pass through each other; ones far past the paper's 1-1000 N/mm
    // are beyond what the DEM's sub-steps can follow.
    for (const char* spring : {"[dem]\nk_n = 0.0\n", "[dem]\nk_s = 1e300\n", "[floor]\nk = 0\n"})
        expect_mentions(error_of("spring", std::string(kGood) + spring),
                        {"expected a value in (0, 100000000] [N/m]"});
}

// A non-zero number too small for a double (1e-400) reads as 0 in TOML: refused, naming the
// literal; a written 0 (in any spelling) and a subnormal stay what they are.
TEST(CaseFile, ANumberThatRoundsToZeroIsRefused) {
    expect_mentions(error_of("underflow", std::string(kGood) + "[fluid]\nviscosity = 1e-400\n"),
                    {"case.toml:", "fluid.viscosity = 1e-400", "rounds to 0"});
    std::string block(kGood);
    block.replace(block.find("x0 = 0.0"), 8, "x0 = 2.5e-400");
    expect_mentions(error_of("underflow_block", block), {"x0 = 2.5e-400", "rounds to 0"});
    for (const char* zero : {"0.0", "0e5", "-0.0", "0.000_0e-400"})
        EXPECT_EQ(error_of("zero", std::string(kGood) + "[fluid]\nviscosity = " + zero + "\n"), "")
            << zero;
    const Case c = load_case(
        write_case("subnormal", std::string(kGood) + "[fluid]\nviscosity = 5e-320 # tiny\n")
            .string());
    EXPECT_GT(c.params.real("fluid.viscosity"), 0.0);
}

TEST(CaseFile, SetOverridesAreCheckedToo) {
    expect_mentions(error_of("set1", kGood, {"time.end=-1"}), {"--set", "time.end"});
    expect_mentions(error_of("set2", kGood, {"nonsense.key=1"}), {"--set", "nonsense.key"});
    expect_mentions(error_of("set3", kGood, {"time.end"}), {"--set", "key=value"});
    // A key given twice (a long command line edited in place): which one was meant is unknown.
    expect_mentions(error_of("set5", kGood, {"time.end=0.5", "time.end=0.7"}),
                    {"--set time.end: given twice ('time.end=0.5' and 'time.end=0.7')"});
    const Case c = load_case(write_case("set4", kGood).string(), {"time.end=0.5"});
    EXPECT_DOUBLE_EQ(c.params.real("time.end"), 0.5);
}

// A --set number is a decimal number as a case file writes one: a sign, digits, a point and an
// exponent. Spaces, hex floats (which strtod reads: 0x1p-7) and trailing text are refused
// alike, for reals and integers; a leading '+' is taken by both.
TEST(CaseFile, SetNumbersAreDecimalNumbers) {
    for (const char* bad : {"time.end=0x1p-7", "time.end=0.5s", "time.end=0.5 s",
                            "time.end=", "time.end=.", "time.end=+", "time.end=1e", "time.end=inf"})
        expect_mentions(error_of("setreal", kGood, {bad}),
                        {"--set: time.end = '", "': expected a real number"});
    for (const char* bad :
         {"bodies.count=0x10", "bodies.count=3.0", "bodies.count=+-3", "bodies.count=3 4"})
        expect_mentions(error_of("setint", kGood, {bad}),
                        {"--set: bodies.count = '", "': expected an integer"});
    // Spaces around the key and the value (one quoted "key = value") are not part of them.
    const Case c = load_case(
        write_case("setplus", kGood).string(),
        {"time.end=+0.5", "time.courant=.1", "probes.interval = 2E-3 ", " bodies.seed= +7"});
    EXPECT_DOUBLE_EQ(c.params.real("time.end"), 0.5);
    EXPECT_DOUBLE_EQ(c.params.real("time.courant"), 0.1);
    EXPECT_DOUBLE_EQ(c.params.real("probes.interval"), 2e-3);
    EXPECT_EQ(c.params.integer("bodies.seed"), 7);
    expect_mentions(error_of("setbig", kGood, {"time.end=1e400"}),
                    {"--set: time.end = '1e400': expected a real number a double can hold"});
}

TEST(CaseFile, OverlappingBlocks) {
    const std::string two = std::string(kGood) +
                            "[[fluid_block]]\nshape = \"rect\"\nx0 = 0.2\nx1 = 0.5\ny1 = 0.1\n";
    expect_mentions(error_of("overlap", two), {"overlaps", "[[fluid_block]] #1"});
}

// Overlaps narrower than a particle are overlaps too (the check is of the blocks' area, not of
// sample points), touching is not, and a block too thin to hold a particle adds no water.
TEST(CaseFile, ThinOverlapsTouchingBlocksAndEmptyBlocks) {
    const std::string base = "[particles]\nl0 = 0.005\n[flume]\nlength = 0.2\nheight = 0.3\n";
    auto rect = [](const char* x0, const char* x1, const char* y0, const char* y1) {
        return std::string("[[fluid_block]]\nx0 = ") + x0 + "\nx1 = " + x1 + "\ny0 = " + y0 +
               "\ny1 = " + y1 + "\n";
    };
    expect_mentions(
        error_of("thin_x", base + rect("0", "0.1", "0", "0.1") + rect("0.098", "0.2", "0", "0.1")),
        {"[[fluid_block]] #2", "overlaps", "#1"});
    expect_mentions(
        error_of("thin_y", base + rect("0", "0.2", "0", "0.1") + rect("0", "0.2", "0.099", "0.2")),
        {"overlaps"});
    // Triangles whose sloping tops cross inside the common range.
    const std::string tri_a =
        "[[fluid_block]]\nshape = \"triangle\"\nx0 = 0\nx1 = 0.2\n"
        "depth_upstream = 0.0\ndepth_downstream = 0.1\n";
    const std::string tri_b =
        "[[fluid_block]]\nshape = \"triangle\"\nx0 = 0\nx1 = 0.2\n"
        "y0 = 0.05\ndepth_upstream = 0.05\ndepth_downstream = 0.0\n";
    expect_mentions(error_of("tri", base + tri_a + tri_b), {"overlaps"});
    EXPECT_EQ(
        error_of("touch", base + rect("0", "0.1", "0", "0.1") + rect("0.1", "0.2", "0", "0.1") +
                              rect("0", "0.2", "0.1", "0.15")),
        "");
    expect_mentions(error_of("sliver", base + rect("0.1", "0.101", "0", "0.1")),
                    {"[[fluid_block]] #1", "holds no particle", "particles.l0 = 0.005"});
    // A disc body wider than the flume is refused before it is built (a mistyped radius).
    expect_mentions(error_of("disc", base + rect("0", "0.2", "0", "0.1") +
                                         "[bodies]\nshape = \"disc\"\nradius = 10\n"
                                         "[[body]]\nx = 0.1\ny = 0.2\n"),
                    {"case.toml:13", "bodies.radius = 10", "fits in the flume"});
}

// A key another shape or kind uses is refused, not ignored: a rect turned into a triangle
// that keeps its y1 would otherwise lose three quarters of its water without a word.
TEST(CaseFile, BlockKeysOfAnotherShapeOrKindAreRefused) {
    const std::string base = "[particles]\nl0 = 0.01\n[flume]\nlength = 1.0\nheight = 0.5\n";
    expect_mentions(error_of("tri_y1", base + "[[fluid_block]]\nshape = \"triangle\"\nx0 = 0\n"
                                              "x1 = 0.5\ndepth_downstream = 0.2\ny1 = 0.2\n"),
                    {"[[fluid_block]] #1", "y1 = 0.2: does not apply to a shape = \"triangle\"",
                     "depth_upstream, depth_downstream"});
    expect_mentions(error_of("rect_depth", base + "[[fluid_block]]\nx0 = 0\nx1 = 0.5\ny1 = 0.2\n"
                                                  "depth_downstream = 0.1\n"),
                    {"depth_downstream = 0.1: does not apply to a shape = \"rect\""});
    const std::string water = base + "[[fluid_block]]\nx0 = 0\nx1 = 0.5\ny1 = 0.2\n";
    expect_mentions(error_of("front_radius", water + "[[probe]]\nkind = \"front\"\n"
                                                     "name = \"front\"\nradius = 0.05\n"),
                    {"[[probe]] #1", "radius = 0.05: does not apply to a kind = \"front\" probe",
                     "its keys: kind, name, origin"});
    expect_mentions(error_of("pressure_body", water + "[[probe]]\nkind = \"pressure\"\n"
                                                      "name = \"p\"\nx = 0.1\ny = 0.1\nbody = 2\n"),
                    {"body = 2: does not apply to a kind = \"pressure\" probe"});
    EXPECT_EQ(error_of("front_ok", water + "[[probe]]\nkind = \"front\"\nname = \"front\"\n"
                                           "origin = 0.0\n"),
              "");
}

TEST(CaseFile, BlockOutsideTheWalls) {
    const std::string out = "[particles]\nl0 = 0.01\n[flume]\nlength = 1.0\nheight = 0.5\n"
                            "[[fluid_block]]\nshape = \"rect\"\nx0 = 0.5\nx1 = 1.2\ny1 = 0.2\n";
    expect_mentions(error_of("outside", out), {"outside the flume", "[[fluid_block]] #1"});
}

TEST(CaseFile, MissingBlockKeyAndUnknownBlockKey) {
    expect_mentions(error_of("missing", "[[fluid_block]]\nshape = \"rect\"\nx0 = 0.0\nx1 = 0.3\n"),
                    {"missing key 'y1'"});
    expect_mentions(error_of("unknownblock", std::string(kGood) + "z9 = 1\n"), {"z9"});
}

TEST(CaseFile, UnreadableFileAndSyntaxError) {
    try {
        load_case("/nonexistent/surge/case");
        FAIL();
    } catch (const CaseError& e) {
        EXPECT_THAT(std::string(e.what()), HasSubstr("/nonexistent/surge/case"));
    }
    expect_mentions(error_of("syntax", "[time\nend = 1\n"), {"case.toml:1", "syntax"});
    // A key given twice is named as written (toml++ alone garbles a quoted one).
    expect_mentions(error_of("twice", "\"time.end\" = 1.0\n\"time.end\" = 2.0\n"),
                    {"case.toml:2", "\"time.end\" (a key given twice)"});
    // A table 40,000 levels deep (a line of 80,000 bytes) overflowed toml++'s stack: refused by
    // its line's length before it is parsed.
    std::string deep = "[a";
    for (int i = 1; i < 40000; ++i) deep += ".a";
    expect_mentions(error_of("deep", kGood + deep + "]\n"),
                    {"case.toml:", ": a line of 80001 bytes; expected at most 20000"});
}

TEST(CaseFile, ExtendsInheritsAndOverrides) {
    write_case("base", std::string(kGood) + "[time]\nend = 3.0\n");
    const fs::path d = write_case("derived", "extends = \"../base\"\n[time]\ndt_max = 5e-4\n");
    const Case c = load_case(d.string());
    EXPECT_EQ(c.name, "derived");
    EXPECT_DOUBLE_EQ(c.params.real("time.end"), 3.0);
    EXPECT_DOUBLE_EQ(c.params.real("time.dt_max"), 5e-4);
    EXPECT_EQ(c.fluid.size(), 1u);
    EXPECT_EQ(c.files.size(), 2u);
    write_case("cycle", "extends = \"../cycle\"\n");
    expect_mentions(error_of("cycle", "extends = \"../cycle\"\n"), {"extends"});
    // Two files naming each other: the cycle named, file by file.
    write_case("ping", "extends = \"../pong\"\n");
    write_case("pong", "extends = \"../ping\"\n");
    expect_mentions(error_of("ping", "extends = \"../pong\"\n"),
                    {"pong/case.toml:1: extends = \"../ping\": a cycle: ", "ping/case.toml -> ",
                     "pong/case.toml -> ", "expected a chain of cases that ends"});
    // A chain too long is named from the case asked for (it named the last file read, which
    // has no extends at all), and a parent that is no case file at the line naming it (it was
    // a TOML syntax error inside the README.md).
    std::vector<fs::path> chain{write_case("chain0", kGood)};
    for (int k = 1; k <= 10; ++k)
        chain.push_back(write_case("chain" + std::to_string(k),
                                   "extends = \"../chain" + std::to_string(k - 1) + "\"\n"));
    expect_mentions(error_of("chain10", "extends = \"../chain9\"\n"),
                    {"chain10/case.toml: extends: more than 8 levels of extends (",
                     "chain10/case.toml -> ", "chain9/case.toml -> ", "chain1/case.toml)"});
    EXPECT_NO_THROW(load_case(chain[8].string()));  // 8 levels: taken
    const fs::path readme = write_case("notes", kGood) / "README.md";
    std::ofstream(readme) << "# A case\n\nIt models = a tank.\n";
    expect_mentions(error_of("to_readme", "extends = \"../notes/README.md\"\n"),
                    {"to_readme/case.toml:1: extends = \"../notes/README.md\": ",
                     "README.md is not a case file: expected a case folder or its case.toml"});
}

// Every committed case, also those in sub-folders (cases/stress/bodies_tank).
TEST(CaseFile, ShippedCasesLoad) {
    int cases = 0;
    for (const auto& e :
         fs::recursive_directory_iterator(std::string(SURGE_SOURCE_DIR) + "/cases")) {
        if (e.path().filename() != "case.toml") continue;
        ++cases;
        EXPECT_NO_THROW(load_case(e.path().parent_path().string())) << e.path();
    }
    EXPECT_GE(cases, 11);
}

// ---- rigid bodies and DEM: bad input is refused before the run, naming the key
namespace {
const char* kTank = R"(
[particles]
l0 = 0.01
[flume]
length = 1.0
height = 0.5
[[fluid_block]]
shape = "rect"
x0 = 0.0
x1 = 0.5
y1 = 0.2
)";
}  // namespace

TEST(CaseFileBodies, OverlappingExplicitBodies) {
    const std::string t = std::string(kTank) + "[[body]]\nx = 0.3\ny = 0.1\n[[body]]\nx = 0.31\ny = 0.1\n";
    expect_mentions(error_of("bodyoverlap", t), {"[[body]] #2", "overlaps [[body]] #1"});
}

TEST(CaseFileBodies, DisconnectedCustomShape) {
    const std::string t = std::string(kTank) +
                          "[bodies]\nshape = \"custom\"\noffsets = \"0,0; 1,0; 5,0\"\n"
                          "[[body]]\nx = 0.3\ny = 0.1\n";
    expect_mentions(error_of("disconnected", t), {"bodies.offsets"});
    const std::string bad = std::string(kTank) +
                            "[bodies]\nshape = \"custom\"\noffsets = \"0,0; x\"\n[[body]]\nx = 0.3\ny = 0.1\n";
    expect_mentions(error_of("badoffsets", bad), {"bodies.offsets", "x,y"});
}

// A body key its shape does not read was ignored without a word (offsets given for the
// default 'plus' bodies built plus-bodies): refused, naming the shape that reads it.
TEST(CaseFileBodies, AKeyTheShapeDoesNotUseIsRefused) {
    const std::string body = "[[body]]\nx = 0.7\ny = 0.3\n";
    expect_mentions(
        error_of("plus_offsets", std::string(kTank) + "[bodies]\noffsets = \"0,0; 1,0\"\n" + body),
        {"case.toml:13: bodies.offsets is set, but bodies.shape = 'plus' does not use it",
         "expected bodies.shape = 'custom'"});
    expect_mentions(
        error_of("line_radius",
                 std::string(kTank) + "[bodies]\nshape = \"line3\"\nradius = 0.02\n" + body),
        {"case.toml:14: bodies.radius = 0.02, but bodies.shape = 'line3' does not use it",
         "or bodies.radius = 0"});
    // The keys each shape reads are taken.
    EXPECT_NO_THROW(load_case(write_case("disc_radius", std::string(kTank) +
                                                            "[bodies]\nshape = \"disc\"\n"
                                                            "radius = 0.02\n" +
                                                            body)
                                  .string()));
    EXPECT_NO_THROW(
        load_case(write_case("custom_offsets",
                             std::string(kTank) +
                                 "[bodies]\nshape = \"custom\"\noffsets = \"0,0; 1,0\"\n" + body)
                      .string()));
}

TEST(CaseFileBodies, NonPositiveDensityAndNegativeSpringsOrFriction) {
    expect_mentions(error_of("density", std::string(kTank) + "[bodies]\ndensity = 0.0\n"),
                    {"bodies.density"});
    // An absurd density (1e300 kg/m^3) had run to the end: bounded as fluid.density is.
    expect_mentions(error_of("dense", std::string(kTank) + "[bodies]\ndensity = 1e300\n"),
                    {"bodies.density = 1e+300: expected a value in [1, 30000] [kg/m^3]"});
    // As light as air at the least (1e-300 kg/m^3 was taken, a body no force can move sanely).
    expect_mentions(error_of("light", std::string(kTank) + "[bodies]\ndensity = 1e-300\n"),
                    {"bodies.density = 1e-300: expected a value in [1, 30000] [kg/m^3]"});
    // A surface threshold below the interior's lattice noise marked every particle (exit 0).
    expect_mentions(error_of("asym", kTank, {"mps.surface_asymmetry=1e-300"}),
                    {"mps.surface_asymmetry = 1e-300: expected a value in [0.1, 1]"});
    expect_mentions(error_of("window", kTank, {"render.window_length=1e300"}),
                    {"render.window_length = 1e+300: expected a value in (0, 1000] [m]"});
    const std::string b = std::string(kTank) + "[[body]]\nx = 0.3\ny = 0.1\n";
    expect_mentions(error_of("kneg", b + "[dem]\nk_n = -1.0\n"), {"dem.k_n"});
    expect_mentions(error_of("muneg", b + "[floor]\nmu = -0.5\n"), {"floor.mu"});
    expect_mentions(error_of("eneg", b + "[dem]\nrestitution = 0.0\n"), {"dem.restitution"});
}

TEST(CaseFileBodies, RegionThatCannotHoldTheBodies) {
    const std::string t = std::string(kTank) +
                          "[bodies]\ncount = 500\nregion_x0 = 0.1\nregion_x1 = 0.3\n"
                          "region_y0 = 0.0\nregion_y1 = 0.1\n";
    expect_mentions(error_of("region", t), {"bodies.count", "region"});
}

TEST(CaseFileBodies, AGenerationBoxOutsideTheFlumeNamesTheEdgeAndWhereItWasSet) {
    const std::string t = std::string(kTank) +
                          "[bodies]\ncount = 5\nregion_x0 = 0.1\nregion_x1 = 0.3\n"
                          "region_y0 = 0.0\nregion_y1 = 0.1\n";
    expect_mentions(error_of("box_x1", t, {"bodies.region_x1=10"}),
                    {"--set: bodies.region_x1 = 10 m", "inside the flume", "flume.length"});
    const std::string below = std::string(kTank) +
                              "[bodies]\ncount = 5\nregion_x0 = 0.1\nregion_x1 = 0.3\n"
                              "region_y0 = -0.1\nregion_y1 = 0.1\n";
    expect_mentions(error_of("box_y0", below),
                    {"case.toml:", "bodies.region_y0 = -0.1 m", "the bed"});
}

// Found by a fuzz of case files (2026-12-18): names that cannot name a folder or a column, a
// NUL that cut the message short, and the body checks' errors without the line of the key.
TEST(CaseFile, NamesAFolderOrAColumnCannotTakeAreRefusedAndErrorsKeepTheirLine) {
    using namespace std::string_literals;
    expect_mentions(error_of("nul_name", std::string(kGood) + "[case]\nname = \"a\\u0000b\"\n"),
                    {"case.toml:", "case.name", "NUL character", "expected text without one"});
    expect_mentions(error_of("tab_name", std::string(kGood) + "[case]\nname = \"a\\tb\"\n"),
                    {"case.toml:", "case.name holds a control character"});
    expect_mentions(error_of("long_name", kGood, {"case.name="s + std::string(300, 'n')}),
                    {"--set", "case.name is 300 bytes long; expected at most 200"});
    expect_mentions(error_of("blank_name", std::string(kGood) + "[case]\nname = \"  \"\n"),
                    {"case.name", "not blanks"});
    const std::string probe =
        std::string(kGood) + "[[probe]]\nkind = \"pressure\"\nx = 0.1\ny = 0.05\nname = ";
    expect_mentions(error_of("blank_probe", probe + "\"   \"\n"), {"[[probe]] #1", "not blanks"});
    expect_mentions(error_of("nul_probe", probe + "\"a\\u0000b\"\n"),
                    {"[[probe]] #1", "control character"});
    // A pressure probe needs its position (the parameter table said x and y had defaults).
    expect_mentions(error_of("no_x", std::string(kGood) + "[[probe]]\nkind = \"pressure\"\n"
                                                          "name = \"p\"\ny = 0.05\n"),
                    {"[[probe]] #1", "missing key 'x'", "(required)"});
    expect_mentions(error_of("nul_extends", "extends = \"../a\\u0000b\"\n"),
                    {"case.toml:1: extends", "NUL character", "expected the path"});
    const std::string custom = std::string(kTank) +
                               "[bodies]\nshape = \"custom\"\noffsets = \"a,b;1,0\"\n"
                               "[[body]]\nx = 0.7\ny = 0.3\n";
    expect_mentions(error_of("offsets", custom), {"case.toml:14: bodies.offsets: 'a,b'"});
    const std::string apart = std::string(kTank) +
                              "[bodies]\nshape = \"custom\"\noffsets = \"0,0;5,0\"\n"
                              "[[body]]\nx = 0.7\ny = 0.3\n";
    expect_mentions(error_of("apart", apart), {"case.toml:14: bodies.offsets: "});
    const std::string many = std::string(kTank) +
                             "[bodies]\ncount = 1000\nregion_x0 = 0.6\nregion_x1 = 0.7\n"
                             "region_y0 = 0.05\nregion_y1 = 0.2\n";
    expect_mentions(error_of("many", many), {"case.toml:13: bodies.count = 1000"});
}

TEST(CaseFileBodies, BodyProbeNeedsAnExistingWholeBodyNumber) {
    const std::string b = std::string(kTank) + "[[body]]\nx = 0.3\ny = 0.1\n";
    const std::string probe = "[[probe]]\nkind = \"body_vx\"\nname = \"b\"\n";
    EXPECT_EQ(error_of("bodyprobe_ok", b + probe + "body = 0\n"), "");
    expect_mentions(error_of("bodyprobe_range", b + probe + "body = 1\n"),
                    {"probe 'b'", "body = 1", "1 bodies"});
    expect_mentions(error_of("bodyprobe_whole", b + probe + "body = 0.5\n"), {"whole body number"});
}

TEST(CaseFileBodies, NoFluidAndNoBodiesIsRefused) {
    const std::string t = "[particles]\nl0 = 0.01\n[flume]\nlength = 1.0\nheight = 0.5\n";
    expect_mentions(error_of("empty", t), {"[[fluid_block]]", "[[body]]"});
    EXPECT_EQ(error_of("bodies_only", t + "[[body]]\nx = 0.3\ny = 0.1\n"), "");
}

TEST(CaseFile, AFrontProbesNameContainsFront) {
    const std::string probe = std::string(kGood) + "[[probe]]\nkind = \"front\"\n";
    EXPECT_EQ(error_of("front_ok", probe + "name = \"front_toe\"\n"), "");
    expect_mentions(error_of("front_tip", probe + "name = \"tip\"\n"),
                    {"front_tip/case.toml", "probe name = \"tip\"", "must contain 'front'"});
}

TEST(CaseFile, NearMissesGetTheNearestKey) {
    expect_mentions(error_of("near1", std::string(kGood) + "[fluid]\nviscosty = 1e-6\n"),
                    {"fluid.viscosty", "did you mean 'fluid.viscosity'"});
    expect_mentions(error_of("near2", std::string(kGood) + "[fluidd]\ndensity = 1000\n"),
                    {"did you mean 'fluid.density'"});
    expect_mentions(error_of("near3", kGood, {"particles.l00=0.01"}),
                    {"--set", "did you mean 'particles.l0'"});
    // A block's own key where only scalars go (a study's grid): said so, where it suggested
    // the key itself ("did you mean 'fluid_block[].x0'?").
    const std::string block = unknown_parameter("fluid_block[].x0");
    expect_mentions(block, {"'fluid_block[].x0' is a key of a [[fluid_block]] block"});
    EXPECT_THAT(block, Not(HasSubstr("did you mean")));
}

// Bodies asked for with --set in a case that has no generation box: the message names the
// --set, the count and the box it found, not the case file.
TEST(CaseFile, BodiesWithoutAGenerationBoxNameWhereTheCountCameFrom) {
    expect_mentions(error_of("nobox", kGood, {"bodies.count=5"}),
                    {"--set", "bodies.count = 5", "generation box", "[0, 0] x [0, 0] m",
                     "wider and taller than one body"});
}

// A mistyped l0, flume length or interval is refused at once, not after minutes of allocating
// (before this check, l0 = 1e-9 grew by 300 MB/s and flume.length = 1e9 overflowed an int).
TEST(CaseFile, RunsTooLargeToBuildOrFinishAreRefused) {
    expect_mentions(error_of("huge1", kGood, {"particles.l0=1e-9"}),
                    {"particles.l0", "1e-09", "particles", "expected at most"});
    expect_mentions(error_of("huge2", kGood, {"flume.length=1e9"}),
                    {"particles.l0", "1000000000 m", "expected at most"});
    expect_mentions(error_of("steps1", kGood, {"probes.interval=1e-12"}),
                    {"probes.interval", "1e-12", "steps", "expected at most"});
    expect_mentions(error_of("steps2", kGood, {"time.dt_mode=fixed", "time.dt=1e-12"}),
                    {"time.dt ", "steps"});
    expect_mentions(error_of("steps3", kGood, {"time.dt_max=1e-12"}), {"time.dt_max", "steps"});
    // The shipped cases are far from the limits (ShippedCasesLoad), and so is a fine dam break.
    EXPECT_EQ(error_of("fine", kGood, {"particles.l0=0.0005"}), "");
}

// A check across keys names where the value came from: --set, or the file and line, in the
// parent case when it comes from there; and a missing parent is named with the extends line.
TEST(CaseFile, CrossKeyErrorsNameTheValuesSource) {
    expect_mentions(error_of("win_set", kGood, {"load.average_window=4"}),
                    {"--set", "load.average_window = 4", "odd"});
    write_case("win_parent", std::string(kGood) + "[load]\naverage_window = 6\n");
    expect_mentions(error_of("win_child", "extends = \"../win_parent\"\n"),
                    {"win_parent/case.toml:13", "load.average_window = 6"});
    expect_mentions(error_of("orphan", "extends = \"../no_such_parent\"\n"),
                    {"orphan/case.toml:1", "extends = \"../no_such_parent\"", "no such case file"});
    expect_mentions(error_of("probes", kGood, {"probes.interval=5", "time.end=0.5"}),
                    {"--set", "probes.interval = 5", "at most time.end"});
    expect_mentions(error_of("block_set", kGood, {"fluid_block[].x0=0.1"}),
                    {"--set", "fluid_block[].x0", "[[fluid_block]] blocks"});
}

// --end-time replaces time.end, so it meets the same limit on the number of steps.
TEST(CaseFile, EndTimeMeetsTheStepLimit) {
    const Case c = load_case(write_case("end_time", kGood).string());
    EXPECT_NO_THROW(check_run_size(c, 10.0));
    try {
        check_run_size(c, 1e9);
        FAIL() << "expected an error";
    } catch (const CaseError& e) {
        expect_mentions(e.what(), {"--end-time 1000000000", "steps", "expected at most"});
    }
    // And a shorter --end-time makes a run feasible that time.end would not be.
    const fs::path d = write_case("end_time_short", kGood);
    expect_mentions(error_of("end_time_short", kGood, {"probes.interval=1e-8", "time.end=2"}),
                    {"time.end = 2 s", "expected at most"});
    EXPECT_NO_THROW(load_case(d.string(), {"probes.interval=1e-8", "time.end=2"}, 0.01));
}

// A mistyped frame or sample interval is refused with the counts it would give, whether or
// not the run writes pictures: every frame and sample time ends a step.
TEST(CaseFile, TooManyFramesOrSamplesAreRefused) {
    expect_mentions(error_of("frames", kGood, {"output.interval=1e-6", "time.end=1"}),
                    {"output.interval = 1e-06 s", "1000000 frame times", "at most 50000"});
    expect_mentions(error_of("samples", kGood, {"probes.interval=1e-7", "time.end=1"}),
                    {"probes.interval = 1e-07 s", "10000000 load samples", "at most 1000000"});
    EXPECT_EQ(error_of("fine", kGood, {"output.interval=2e-5", "time.end=1"}), "");
    EXPECT_EQ(error_of("fine_samples", kGood, {"probes.interval=1e-6", "time.end=1"}), "");
}

// The settled deposit is cached after 15-40 s of settling: a cache folder that cannot hold it
// is refused when the case loads, not found then.
TEST(CaseFile, ADepositCacheFolderThatCannotBeMadeIsRefused) {
    const std::string debris = std::string(SURGE_SOURCE_DIR) + "/cases/debris_surge";
    const fs::path dir = surge::test::test_dir("cache_dir");
    std::ofstream(dir / "afile") << "not a folder\n";
    auto error = [&](const std::string& value) {
        try {
            load_case(debris, {"deposit.cache_dir=" + value});
            return std::string();
        } catch (const CaseError& e) {
            return std::string(e.what());
        }
    };
    expect_mentions(error((dir / "afile").string()),
                    {"--set: deposit.cache_dir = '", "afile is not a folder"});
    expect_mentions(error((dir / "afile/sub").string()), {"afile is not a folder"});
    expect_mentions(error(""), {"deposit.cache_dir = '': expected a folder path"});
    fs::remove(dir / "dangling");
    fs::create_symlink(dir / "nowhere", dir / "dangling");
    expect_mentions(error((dir / "dangling").string()), {"a symbolic link to nothing"});
    EXPECT_EQ(error((dir / "new/deeper").string()), "");
    EXPECT_FALSE(fs::exists(dir / "new")) << "loading a case creates nothing";
    // Without settling, the folder is not used.
    EXPECT_NO_THROW(load_case(debris, {"deposit.cache_dir=", "deposit.settle=false"}));
}

TEST(CaseFile, LoadWallMustExistAndNameMustBePlain) {
    expect_mentions(error_of("gate", kGood, {"load.wall=gate"}),
                    {"load.wall", "gate", "no such wall"});
    expect_mentions(error_of("end", kGood, {"flume.end_wall=false"}),
                    {"load.wall", "end", "flume.end_wall"});
    expect_mentions(error_of("name", kGood, {"case.name=../../elsewhere"}),
                    {"case.name", "../../elsewhere", "plain name"});
    EXPECT_EQ(error_of("up", kGood, {"load.wall=upstream"}), "");
}

// The gate a settling deposit needs (flume.gate_open_time = 0, deposit.settle) is checked like a
// timed gate: inside the flume, and no fluid block across it (the scene would leave a hole).
TEST(CaseFile, TheSettlingGateIsCheckedToo) {
    expect_mentions(error_of("gate_out", kGood, {"flume.gate_x=2.0", "deposit.settle=true"}),
                    {"flume.gate_x", "inside the flume"});
    expect_mentions(error_of("gate_cross", kGood, {"flume.gate_x=0.2", "deposit.settle=true"}),
                    {"x1 = 0.3", "reaches past the gate", "flume.gate_x = 0.2"});
    EXPECT_EQ(error_of("gate_ok", kGood, {"flume.gate_x=0.3", "deposit.settle=true"}), "");
}

// The gate is a slab of wall then dummy particles downstream of gate_x: everything stays
// upstream of it (fluid inside the slab would take the gate's particles, and its downstream side
// holds nothing out), and the slab must fit before the flume's end.
TEST(CaseFile, EverythingStaysUpstreamOfTheGateAndTheGateFits) {
    const std::vector<std::string> gate = {"flume.gate_x=0.1", "flume.gate_open_time=0.1"};
    // A block downstream of gate_x, inside the gate's 6 l0 or beyond it.
    std::string down = kGood;
    down.replace(down.find("x0 = 0.0"), 8, "x0 = 0.12");
    expect_mentions(error_of("gate_down", down, gate), {"reaches past the gate", "upstream"});
    // The gate's 6 layers (0.06 m) from 0.95 m run past the 1 m flume.
    std::string near_end = kGood;
    expect_mentions(
        error_of("gate_end", near_end, {"flume.gate_x=0.95", "flume.gate_open_time=0.1"}),
        {"flume.gate_x = 0.95", "6 layers", "do not fit", "expected flume.gate_x <= 0.94"});
    EXPECT_EQ(error_of("gate_fits", kGood, {"flume.gate_x=0.94", "flume.gate_open_time=0.1"}), "");
    // A body inside the gate, or past it; one upstream of it loads.
    const std::string body = std::string(kGood) + "[[body]]\nx = 0.105\ny = 0.25\n";
    EXPECT_EQ(error_of("body_upstream", body,
                       {"flume.gate_x=0.3", "flume.gate_open_time=0.1", "bodies.shape=single"}),
              "");
    std::string in_gate = std::string(kGood) + "[[body]]\nx = 0.305\ny = 0.25\n";
    expect_mentions(
        error_of("body_in_gate2", in_gate,
                 {"flume.gate_x=0.3", "flume.gate_open_time=0.1", "bodies.shape=single"}),
        {"x = 0.305", "into or past the gate", "flume.gate_x = 0.3"});
    // A generation box that runs past the gate.
    expect_mentions(error_of("region_past_gate", kGood,
                             {"flume.gate_x=0.3", "flume.gate_open_time=0.1", "bodies.count=2",
                              "bodies.region_x0=0.05", "bodies.region_x1=0.5",
                              "bodies.region_y0=0.21", "bodies.region_y1=0.45"}),
                    {"bodies.region_x1 = 0.5", "upstream of the gate, flume.gate_x"});
}

TEST(CaseFile, AFrontProbesOriginIsAlongTheFlume) {
    const std::string probe =
        std::string(kGood) + "[[probe]]\nkind = \"front\"\nname = \"front\"\norigin = 50\n";
    expect_mentions(error_of("front_origin", probe), {"origin = 50", "[0, 1] m"});
    std::string ok = probe;
    ok.replace(ok.find("origin = 50"), 11, "origin = 0.2");
    EXPECT_EQ(error_of("front_origin_ok", ok), "");
}

TEST(CaseFile, AFolderOrDeviceIsNotACaseFile) {
    const fs::path dir = surge::test::test_dir();
    fs::create_directories(dir / "case.toml");
    try {
        load_case(dir.string());
        FAIL();
    } catch (const CaseError& e) {
        expect_mentions(e.what(), {"case.toml", "not a regular file"});
    }
}

// Lists in strings are read whole: a stray unit or third number is an error, not ignored, and
// the render times are checked even when the run renders nothing.
TEST(CaseFile, ListValuesAreReadWhole) {
    expect_mentions(error_of("times1", kGood, {"render.contact_sheet_times=-0.1,0.1s"}),
                    {"render.contact_sheet_times", "'0.1s'", "expected comma-separated times"});
    expect_mentions(error_of("times2", kGood, {"render.contact_sheet_times=a,b"}),
                    {"render.contact_sheet_times", "'a'"});
    expect_mentions(error_of("times3", kGood, {"render.contact_sheet_times=0.1,0"}),
                    {"ascending"});
    expect_mentions(error_of("times4", kGood, {"render.peak_sheet_times=0,-0.1"}),
                    {"render.peak_sheet_times", "ascending"});
    expect_mentions(error_of("times5", kGood, {"render.peak_sheet_times=0,x"}),
                    {"render.peak_sheet_times", "'x'"});
    expect_mentions(error_of("offsets", kGood,
                             {"bodies.count=1", "bodies.shape=custom",
                              "bodies.offsets=0,0; 1,0,5", "bodies.region_x0=0.05",
                              "bodies.region_x1=0.25", "bodies.region_y0=0.02",
                              "bodies.region_y1=0.15"}),
                    {"bodies.offsets", "'", "expected 'x,y' pairs"});
}
