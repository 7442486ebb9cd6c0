// `orilla validate`: the expressions of the dimensionless mappings, case files refused
// with the file and the field named, a small case run end to end (a band that fails is reported
// and the command still succeeds; a diverged run is a result), and the coarse validation of every
// case in assets/scenes/validation — the CI run: it fails only on a crash or a missing output.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>

#include "app/expression.h"
#include "app/table.h"
#include "app/validate.h"
#include "render/image.h"
#include "sim/core/error.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;

namespace {

double eval(const std::string& text, std::map<std::string, double> v = {}) {
    std::vector<std::string> names;
    for (const auto& [k, x] : v) names.push_back(k);
    return app::Expression(text, names, "test")(v);
}

std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(Expression, FollowsTheRulesOfArithmetic) {
    EXPECT_DOUBLE_EQ(eval("1 + 2 * 3"), 7);
    EXPECT_DOUBLE_EQ(eval("(1 + 2) * 3"), 9);
    EXPECT_DOUBLE_EQ(eval("2 ^ 3 ^ 2"), 512);  // right-associative
    EXPECT_DOUBLE_EQ(eval("-2 ^ 2"), -4);
    EXPECT_DOUBLE_EQ(eval("2 ^ -1"), 0.5);
    EXPECT_DOUBLE_EQ(eval("8 / 4 / 2"), 1);
    EXPECT_DOUBLE_EQ(eval("1.5e3 - -2"), 1502);
    EXPECT_DOUBLE_EQ(eval("max(abs(-3), min(2, 5)) + sqrt(16) + log(exp(1))"), 8);
    const double a = 0.05715, g = 9.81;
    EXPECT_DOUBLE_EQ(eval("t * sqrt(2 * g / a)", {{"t", 0.1}, {"g", g}, {"a", a}}), 0.1 * std::sqrt(2 * g / a));
}

TEST(Expression, ErrorsNameTheTextAndThePlace) {
    const std::string unknown = errorOf([] { app::Expression("t * b", {"t", "a"}, "case.json: /checks/0/x"); });
    EXPECT_NE(unknown.find("case.json: /checks/0/x"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("unknown name 'b'"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("known: t, a"), std::string::npos) << unknown;
    EXPECT_NE(errorOf([] { app::Expression("(1 + 2", {}, "w"); }).find("expected ')'"), std::string::npos);
    EXPECT_NE(errorOf([] { app::Expression("1 +", {}, "w"); }).find("character 4"), std::string::npos);
    EXPECT_NE(errorOf([] { app::Expression("1 2", {}, "w"); }).find("unexpected text"), std::string::npos);
    EXPECT_NE(errorOf([] { app::Expression("min(1)", {}, "w"); }).find("takes 2"), std::string::npos);
    EXPECT_NE(errorOf([] { app::Expression("cos(1)", {}, "w"); }).find("unknown function"), std::string::npos);
}

// A small Martin & Moyce case at a/10 for 0.1 s: two coarse resolutions, one fine one (not run at
// --resolution coarse), a band no run can meet and one every run meets.
std::string writeSmallCase(const std::string& dir, const std::string& checks) {
    const std::string scene = test::sourcePath("assets/scenes/validation/martin_moyce_2d.json");
    const std::string path = dir + "/small.case.json";
    std::ofstream(path) << R"j({
  "case": "small", "title": "Small dam break", "scene": ")j" << scene << R"j(",
  "set": ["time.duration=0.1"],
  "constants": { "a": 0.05715 },
  "resolutions": [
    { "name": "a-10", "level": "coarse", "set": ["fluid.spacing=0.005715"] },
    { "name": "a-10-blowup", "level": "coarse", "set": ["fluid.spacing=0.005715", "time.step=fixed",
      "time.dt=0.02", "time.rejection=off"] },
    { "name": "a-20", "level": "fine", "set": ["fluid.spacing=0.0028575"] }
  ],
  "checks": )j" << checks << "}\n";
    return path;
}

const char* kSmallChecks = R"j([
    { "name": "front", "kind": "series", "probe": "front", "x": "t * sqrt(2 * g / a)", "y": "front / a",
      "reference": { "file": "martin_moyce_1952_surge_front_table_a2.25in_ocellaris.csv", "x": "T", "y": "Z" },
      "bands": [ { "type": "relative", "from": 0.4, "to": 1.3, "lower": 0.5, "upper": 0.6 } ] },
    { "name": "penetration", "kind": "value", "source": "metrics:penetrating", "reduce": "max",
      "lower": 0, "upper": 0 }
  ])j";

TEST(Validate, ReportsFailingBandsAndDivergedRunsAndSucceeds) {
    const std::string dir = test::tempDir("validate_small");
    const std::string casePath = writeSmallCase(dir, kSmallChecks);
    const std::string out = dir + "/out";
    std::string log;
    ASSERT_EQ(test::runOrilla("validate " + casePath + " --methods perea_cordero,akinci2012 --quiet --out " + out, &log), 0)
        << log;
    for (const char* f : {"report.md", "summary.csv", "validate.json", "small/front.png", "small/front.csv",
                          "small/penetration.png", "small/penetration.csv"})
        EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
    for (const char* m : {"perea_cordero", "akinci2012"}) {
        EXPECT_TRUE(fs::exists(out + "/small/a-10/" + m + "/run.json")) << m;
        EXPECT_FALSE(fs::exists(out + "/small/a-20/" + m)) << "a fine resolution ran at --resolution coarse";
    }
    const render::Image plot = render::readPng(out + "/small/front.png");
    EXPECT_GT(plot.width, 0);
    const std::string report = test::readText(out + "/report.md");
    EXPECT_NE(report.find("| small | front | a-10 | **fail** | **fail** |"), std::string::npos) << report;
    EXPECT_NE(report.find("| small | penetration | a-10 | pass | pass |"), std::string::npos) << report;
    // Akinci's walls do not survive 0.02 s steps (the paper's method may: its velocity restriction).
    EXPECT_NE(report.find("| small | front | a-10-blowup | "), std::string::npos) << report;
    EXPECT_NE(report.find("| small | penetration | a-10-blowup | pass | **diverged** |"), std::string::npos) << report;
    const size_t row = report.find("| a-10-blowup | akinci2012 | ");
    ASSERT_NE(row, std::string::npos);
    const std::string line = report.substr(row, report.find('\n', row) - row);
    EXPECT_NE(line.find("| diverged: "), std::string::npos) << line;  // the runs table says why
    // summary.csv: the front's relative error at the table's points, measured, outside [0.5, 0.6].
    const app::Table s = app::readTable(out + "/summary.csv");
    EXPECT_EQ(s.rows.size(), 2u * 2 * 2);  // 2 resolutions x 2 methods x (1 band + 1 value), a run without samples too
    const std::vector<double> value = s.column("value"), valueMax = s.column("value_max");
    bool measured = false;
    for (size_t i = 0; i < value.size(); ++i)
        if (std::isfinite(valueMax[i])) {
            measured = true;
            EXPECT_LT(value[i], 0.5);  // a front within 50 % of the experiment
            EXPECT_LE(value[i], valueMax[i]);
        }
    EXPECT_TRUE(measured);
    // --reuse evaluates the finished runs again without running them: the same numbers.
    const std::string summary = test::readText(out + "/summary.csv");
    ASSERT_EQ(test::runOrilla("validate " + casePath + " --methods perea_cordero,akinci2012 --reuse --out " + out, &log), 0)
        << log;
    EXPECT_NE(log.find("completed before, reused"), std::string::npos) << log;
    EXPECT_NE(log.find("diverged before, reused"), std::string::npos) << log;
    EXPECT_EQ(test::readText(out + "/summary.csv"), summary);
    // The CSV behind the plot holds the reference and one curve per run.
    const std::string csv = test::readText(out + "/small/front.csv");
    EXPECT_NE(csv.find("reference:"), std::string::npos);
    EXPECT_NE(csv.find("run,a-10,perea_cordero,"), std::string::npos);
    EXPECT_NE(csv.find("run,a-10,akinci2012,"), std::string::npos);
}

TEST(Validate, RefusesBadCasesNamingTheFileAndField) {
    const std::string dir = test::tempDir("validate_bad");
    auto refuses = [&](const std::string& checks, const std::string& expect) {
        const std::string path = writeSmallCase(dir, checks);
        const std::string e = errorOf([&] { app::loadValidationCase(path); });
        EXPECT_NE(e.find(path), std::string::npos) << e;
        EXPECT_NE(e.find(expect), std::string::npos) << "expected '" << expect << "' in: " << e;
    };
    refuses(R"j([{ "name": "x", "kind": "series", "probe": "nope", "x": "t", "y": "v",
                  "reference": { "file": "martin_moyce_1952_surge_front_table_a2.25in_ocellaris.csv", "x": "T", "y": "Z" },
                  "bands": [ { "type": "relative", "from": 0, "to": 1, "lower": 0, "upper": 1 } ] }])j",
            "/checks/0/probe: the scene");
    refuses(R"j([{ "name": "x", "kind": "series", "probe": "front", "x": "t * b", "y": "v",
                  "reference": { "file": "martin_moyce_1952_surge_front_table_a2.25in_ocellaris.csv", "x": "T", "y": "Z" },
                  "bands": [ { "type": "relative", "from": 0, "to": 1, "lower": 0, "upper": 1 } ] }])j",
            "/checks/0/x");
    refuses(R"j([{ "name": "x", "kind": "series", "probe": "front", "x": "t", "y": "v",
                  "reference": { "file": "missing.csv", "x": "T", "y": "Z" },
                  "bands": [ { "type": "relative", "from": 0, "to": 1, "lower": 0, "upper": 1 } ] }])j",
            "/checks/0/reference/file");
    refuses(R"j([{ "name": "x", "kind": "series", "probe": "front", "x": "t", "y": "v",
                  "reference": { "file": "martin_moyce_1952_surge_front_table_a2.25in_ocellaris.csv", "x": "T", "y": "Z" },
                  "bands": [ { "type": "within", "from": 0, "to": 1, "lower": 0, "upper": 1 } ] }])j",
            "/checks/0/bands/0/type");
    refuses(R"j([{ "name": "x", "kind": "value", "source": "metrics:penetrating", "lower": 1, "upper": 0 }])j",
            "/checks/0/upper");
    refuses(R"j([{ "name": "x", "kind": "value", "source": "metrics:penetrating", "lower": 0, "upper": 0, "colour": 1 }])j",
            "/checks/0/colour: unknown key");
    refuses(R"j([{ "name": "x", "kind": "histogram" }])j", "/checks/0/kind");
    // On the command line: exit 1, the message names the case, and nothing is written.
    std::string log;
    EXPECT_EQ(test::runOrilla("validate no_such_case --out " + dir + "/out", &log), 1);
    EXPECT_NE(log.find("no_such_case"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("validate --resolution medium --out " + dir + "/out", &log), 2);  // usage
    EXPECT_NE(log.find("--resolution"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("validate --methods perea_cordero,sph --out " + dir + "/out", &log), 2);
    EXPECT_NE(log.find("unknown boundary method 'sph'"), std::string::npos) << log;
    EXPECT_FALSE(fs::exists(dir + "/out"));
}

// The CI run of the validation: every case at its coarse resolutions, the four methods, on the CPU.
// Bands are reported, not enforced here (the physics tests enforce theirs); what must hold is that
// every run produced its outputs and every check its plot and its CSV.
TEST(Validate, CoarseRunsEveryCaseAndWritesEveryOutput) {
    const std::string out = test::tempDir("validate_coarse");
    std::string log;
    ASSERT_EQ(test::runOrilla("validate --resolution coarse --backend cpu --quiet --cases " +
                                  test::sourcePath("assets/scenes/validation") + " --out " + out,
                              &log),
              0)
        << log;
    const std::string report = test::readText(out + "/report.md");
    int cases = 0;
    for (const auto& e : fs::directory_iterator(test::sourcePath("assets/scenes/validation"))) {
        const std::string n = e.path().filename().string();
        if (n.size() < 10 || n.substr(n.size() - 10) != ".case.json") continue;
        ++cases;
        const app::ValidationCase c = app::loadValidationCase(e.path().string());
        SCOPED_TRACE(c.name);
        EXPECT_NE(report.find("## " + c.title), std::string::npos);
        for (const app::Check& k : c.checks) {
            EXPECT_TRUE(fs::exists(out + "/" + c.name + "/" + k.name + ".png")) << k.name;
            EXPECT_TRUE(fs::exists(out + "/" + c.name + "/" + k.name + ".csv")) << k.name;
        }
        for (const app::Resolution& r : c.resolutions) {
            if (r.level != "coarse") continue;
            for (const std::string& m : app::defaultValidateMethods()) {
                const std::string run = test::readText(out + "/" + c.name + "/" + r.name + "/" + m + "/run.json");
                EXPECT_TRUE(run.find("\"completed\"") != std::string::npos || run.find("\"diverged\"") != std::string::npos)
                    << r.name << " " << m;
            }
        }
    }
    EXPECT_GE(cases, 4);
    // The report is kept for CI's log.
    std::printf("%s\n", report.substr(0, report.find("\n## ", report.find("checks pass"))).c_str());
}

}  // namespace
