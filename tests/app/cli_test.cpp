// `orilla run` as a user meets it: the outputs it promises, params.json loadable as a scene,
// bad input named by file and JSON pointer with a non-zero exit and no outputs, and a diverging
// run stopped with a message, exit code 3 and the last good snapshot kept.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "app/runner.h"
#include "sim/core/error.h"
#include "sim/scene_loader.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;

namespace {

TEST(Cli, RunWritesEveryOutput) {
    const std::string out = test::tempDir("cli_outputs");
    std::string log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") +
                                  " --set fluid.spacing=0.04 --steps 12 --out " + out, &log), 0) << log;
    EXPECT_NE(log.find("done: 12 steps"), std::string::npos) << log;
    const std::string metrics = test::readText(out + "/metrics.csv");
    EXPECT_EQ(metrics.rfind("step,time,dt,ms_step,density_error_mean,density_error_max,iterations,"
                            "converged,kinetic_energy,cfl_max,penetrating,lost,overlapping,first_layer_gap,"
                            "rejected,density_error_max_near_wall,density_error_max_bulk\n", 0), 0u);
    size_t rows = 0;
    for (char c : metrics) rows += c == '\n';
    EXPECT_EQ(rows, 13u);
    for (const char* probe : {"wall_pressure", "gauge_mid", "front"})
        EXPECT_TRUE(fs::exists(out + "/probes/" + probe + ".csv")) << probe;
    EXPECT_EQ(test::readText(out + "/probes/front.csv").rfind("time,front\n", 0), 0u);
    EXPECT_TRUE(fs::exists(out + "/run.json"));
    EXPECT_TRUE(fs::exists(out + "/snapshots/step_000000000.bin"));
    EXPECT_TRUE(fs::exists(out + "/snapshots/step_000000012.bin"));
    // params.json is the effective scene: it loads, and it carries the override.
    const SceneDesc s = loadScene(out + "/params.json");
    EXPECT_FLOAT_EQ(s.fluid.spacing, 0.04f);
    // ... and runs.
    const std::string again = test::tempDir("cli_again");
    EXPECT_EQ(test::runOrilla("run " + out + "/params.json --steps 2 --quiet --out " + again, &log), 0) << log;
}

// run.json counts the steps whose PCISPH predicted density read the neighbour list
// (search.list_predicted_density = auto): every step of a CFL-limited dam break; on the paper's
// fixed-dt set-up only the first ones (7 of its 120), before its particles move more than half a
// smoothing length a step; none with the setting off.
TEST(Cli, RunJsonCountsThePredictedDensitysListSteps) {
    auto listSteps = [](const std::string& name, const std::string& args) {
        const std::string out = test::tempDir(name);
        std::string log;
        EXPECT_EQ(test::runOrilla("run " + args + " --quiet --out " + out, &log), 0) << log;
        return Json::parse(test::readText(out + "/run.json"))["predicted_density_list_steps"].get<long>();
    };
    const std::string dam = test::presetPath("dam_break") + " --set fluid.spacing=0.04 --steps 10";
    EXPECT_EQ(listSteps("cli_list_dam", dam), 10);
    EXPECT_EQ(listSteps("cli_list_dam_off", dam + " --set search.list_predicted_density=off"), 0);
    const long paper =
        listSteps("cli_list_paper", test::presetPath("paper") +
                                        " --set dimension=2 --set boundary.method=perea_cordero --steps 20");
    EXPECT_GT(paper, 0);
    EXPECT_LT(paper, 20);
}

TEST(Cli, ProfileSaysWhereTheStepsTimeGoes) {
    // --profile: run.json's pass_ms holds the step's passes in ms per step; the pressure solve,
    // the density and the neighbour search are among them, and together they take no more than
    // the run's wall time per step.
    const std::string out = test::tempDir("cli_profile");
    std::string log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") +
                                  " --set fluid.spacing=0.04 --steps 10 --profile --out " + out, &log), 0) << log;
    EXPECT_NE(log.find("ms per step by pass"), std::string::npos) << log;
    const Json run = Json::parse(test::readText(out + "/run.json"));
    ASSERT_TRUE(run.contains("pass_ms")) << run.dump();
    double sum = 0;
    for (const char* pass : {"pressure", "density", "neighbour_search", "non_pressure", "integrate"}) {
        ASSERT_TRUE(run["pass_ms"].contains(pass)) << pass;
        EXPECT_GT(run["pass_ms"][pass].get<double>(), 0.0) << pass;
    }
    for (const auto& [pass, ms] : run["pass_ms"].items()) sum += ms.get<double>();
    EXPECT_LE(sum, 1000.0 * run["wall_seconds"].get<double>() / 10);
    // Without the flag nothing is timed.
    const std::string plain = test::tempDir("cli_profile_off");
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") +
                                  " --set fluid.spacing=0.04 --steps 2 --quiet --out " + plain, &log), 0) << log;
    EXPECT_FALSE(Json::parse(test::readText(plain + "/run.json")).contains("pass_ms"));
}

TEST(Cli, BadInputNamesFileAndPointerAndWritesNothing) {
    const std::string dir = test::tempDir("cli_bad");
    const std::string scene = dir + "/broken.json";
    std::ofstream(scene) << R"({"version": 1, "dimension": 2, "fluid": {"spacing": 0.01, "rest_density": -5},
      "fluid_blocks": [{"min": [0,0,0], "max": [0.1,0,0.1]}]})";
    std::string log;
    EXPECT_EQ(test::runOrilla("run " + scene + " --out " + dir + "/out", &log), 1);
    EXPECT_NE(log.find("broken.json: /fluid/rest_density: must be in (0, inf]"), std::string::npos) << log;
    EXPECT_FALSE(fs::exists(dir + "/out"));
    EXPECT_EQ(test::runOrilla("run " + dir + "/missing.json", &log), 1);
    EXPECT_NE(log.find("missing.json: cannot open the scene file"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " --set solver.eta=-1 --out " +
                                  dir + "/out2", &log), 1);
    EXPECT_NE(log.find("/solver/eta"), std::string::npos) << log;
    // Usage errors exit 2 with the command's usage line.
    EXPECT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " --steps 3 --time 1", &log), 2);
    EXPECT_NE(log.find("--steps and --time exclude each other"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " --bogus", &log), 2);
    EXPECT_NE(log.find("orilla run: unknown option '--bogus'\nusage: orilla run SCENE [options]"), std::string::npos)
        << log;
    EXPECT_EQ(test::runOrilla("frobnicate", &log), 2);
    EXPECT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " --resume " + dir, &log), 1);
    EXPECT_NE(log.find("no snapshots/ folder"), std::string::npos) << log;
}

// Every command answers --help with its own usage and options (exit 0), `orilla --version` names
// the build's commit, and a command's usage error names the command once.
TEST(Cli, EveryCommandHasItsHelp) {
    std::string log;
    for (const char* c : {"run", "render", "bench", "compare", "validate", "batch", "mesh-info"}) {
        SCOPED_TRACE(c);
        ASSERT_EQ(test::runOrilla(std::string(c) + " --help", &log), 0) << log;
        EXPECT_EQ(log.find("usage: orilla " + std::string(c)), 0u) << log;
        EXPECT_NE(log.find("options:\n      --"), std::string::npos) << log;
        EXPECT_NE(log.find("exit codes:"), std::string::npos) << log;
    }
    ASSERT_EQ(test::runOrilla("--version", &log), 0);
    EXPECT_EQ(log.rfind("orilla ", 0), 0u) << log;
    EXPECT_GT(log.size(), std::string("orilla \n").size()) << log;
    EXPECT_EQ(test::runOrilla("mesh-info --bogus", &log), 2);
    EXPECT_EQ(log.find("orilla mesh-info: orilla"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("bench --bogus", &log), 2);
    EXPECT_EQ(log.find("orilla bench: orilla"), std::string::npos) << log;
}

// `orilla bench --json` says what produced its numbers: the date, the commit, the build's flags,
// the CPU model and the device, beside one result per particle count.
TEST(Cli, BenchJsonRecordsWhatProducedIt) {
    const std::string dir = test::tempDir("cli_bench_json");
    std::string log;
    ASSERT_EQ(test::runOrilla(
                  "bench --particles 3000 --support 2 --steps 1 --warmup 1 --json " + dir + "/b.json", &log),
              0)
        << log;
    const Json b = Json::parse(test::readText(dir + "/b.json"));
    for (const char* key : {"date", "commit", "build", "cpu", "device"}) {
        ASSERT_TRUE(b.contains(key)) << key;
        EXPECT_FALSE(b[key].get<std::string>().empty()) << key;
    }
    EXPECT_EQ(b["date"].get<std::string>().size(), 10u) << b["date"];  // YYYY-MM-DD
    EXPECT_NE(b["build"].get<std::string>().find("CUDA"), std::string::npos)
        << b["build"];  // "no CUDA" or its version
    EXPECT_GE(b.value("cpu_threads", 0), 1);
    ASSERT_EQ(b["results"].size(), 1u);
    EXPECT_GT(b["results"][0].value("ms_per_step", 0.0), 0.0);
}

// Ctrl-C stops between steps: exit 130, run.json says interrupted, the files are whole, and the
// snapshot written at the signal continues with --resume to the same end as an uninterrupted run.
TEST(Cli, InterruptStopsBetweenStepsAndTheRunResumes) {
    const std::string dir = test::tempDir("cli_interrupt");
    const std::string out = dir + "/run";
    std::string log;
    // Long enough not to end by itself (the 2-D tank for 100 s); the signal comes once metrics.csv
    // exists, i.e. within the first steps.
    const int rc = test::interruptOrilla("run " + test::presetPath("hydrostatic") +
                                             " --time 100 --set output.snapshot_every=0 --quiet --out " + out,
                                         out + "/metrics.csv", &log);
    ASSERT_EQ(rc, 130) << log;
    EXPECT_NE(log.find("interrupted at step"), std::string::npos) << log;
    const Json run = Json::parse(test::readText(out + "/run.json"));
    EXPECT_EQ(run.value("status", ""), "interrupted");
    const long steps = run.value("steps", 0l);
    ASSERT_GT(steps, 0);
    char name[64];
    std::snprintf(name, sizeof(name), "/snapshots/step_%09ld.bin", steps);
    EXPECT_TRUE(fs::exists(out + name)) << "no snapshot at the interrupted step " << steps;
    ASSERT_EQ(test::runOrilla("run " + out + "/params.json --resume " + out + " --steps " + std::to_string(steps + 5) +
                                  " --quiet --out " + out, &log), 0)
        << log;
    const Json resumed = Json::parse(test::readText(out + "/run.json"));
    EXPECT_EQ(resumed.value("status", ""), "completed");
    EXPECT_EQ(resumed.value("steps", 0l), steps + 5);
}

// `orilla run --resume DIR` without a SCENE continues with the run's own parameters
// (DIR/params.json): a run made with --set overrides resumes to the same state, bytes for bytes,
// as one uninterrupted run. Given the preset without those overrides, the resume refuses and
// names the run's params.json.
TEST(Cli, ResumeWithoutSceneTakesTheRunsOwnParameters) {
    const std::string dir = test::tempDir("cli_resume_params");
    const std::string sets = " --set fluid.spacing=0.03 --set solver.eta=0.005 --set output.snapshot_every=0 --quiet";
    std::string log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + sets + " --steps 6 --out " + dir + "/part", &log), 0)
        << log;
    ASSERT_EQ(test::runOrilla("run --resume " + dir + "/part --steps 12", &log), 0) << log;
    ASSERT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + sets + " --steps 12 --out " + dir + "/whole", &log),
              0)
        << log;
    const std::string last = "/snapshots/step_000000012.bin";
    ASSERT_TRUE(fs::exists(dir + "/part" + last));
    EXPECT_EQ(test::readText(dir + "/part" + last), test::readText(dir + "/whole" + last));
    EXPECT_EQ(Json::parse(test::readText(dir + "/part/run.json")).value("resumed_from_step", 0l), 6);

    EXPECT_EQ(test::runOrilla("run " + test::presetPath("dam_break") + " --resume " + dir + "/part --steps 14", &log), 1);
    EXPECT_NE(log.find("the run was made with " + dir + "/part/params.json"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("run --resume " + dir + "/none --steps 3", &log), 1);
    EXPECT_NE(log.find("--resume " + dir + "/none: no params.json there"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla("run --steps 3", &log), 2);  // no SCENE and nothing to resume
    EXPECT_NE(log.find("missing SCENE"), std::string::npos) << log;
}

// A reader of the output that went away (`orilla run ... | head`, or tee ended by the same
// Ctrl-C) makes writes fail; the run still finishes and closes its outputs instead of dying of
// SIGPIPE (exit 141) with run.json never saying how it ended.
TEST(Cli, ARunWhoseOutputReaderIsGoneStillFinishes) {
    const std::string out = test::tempDir("cli_sigpipe") + "/run";
    // `true` exits at once, closing the pipe's read end before orilla's first line.
    const std::string cmd = "set -o pipefail; " + test::orillaBinary() + " run " +
                            test::presetPath("hydrostatic") + " --steps 40 --out " + out + " 2>&1 | true";
    const int status = std::system(("bash -c '" + cmd + "'").c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "141: killed by SIGPIPE";
    const Json run = Json::parse(test::readText(out + "/run.json"));
    EXPECT_EQ(run.value("status", ""), "completed");
    EXPECT_EQ(run.value("steps", 0l), 40);
}

TEST(Cli, DivergenceIsCaughtCleanly) {
    // WCSPH at a fixed step 50 times its CFL limit blows up within a few steps.
    const std::string out = test::tempDir("cli_diverge");
    std::string log;
    const int rc = test::runOrilla("run " + test::presetPath("hydrostatic") +
                                       " --set solver.type=wcsph --set time.step=fixed --set time.dt=0.01"
                                       " --set damping.until=0 --steps 200 --quiet --out " + out,
                                   &log);
    EXPECT_EQ(rc, 3) << log;
    EXPECT_NE(log.find("diverged at step"), std::string::npos) << log;
    EXPECT_NE(log.find("last good snapshot"), std::string::npos) << log;
    EXPECT_TRUE(fs::exists(out + "/snapshots/step_000000000.bin"));
    EXPECT_TRUE(fs::exists(out + "/params.json"));
    const Json run = Json::parse(test::readText(out + "/run.json"));
    EXPECT_EQ(run.value("status", ""), "diverged");
    EXPECT_NE(run.value("message", "").find("diverged at step"), std::string::npos) << run.dump();
    // No snapshot of the diverged state, and no half-written file.
    for (const auto& e : fs::directory_iterator(out + "/snapshots"))
        EXPECT_EQ(e.path().extension(), ".bin") << e.path();
}

// Any other error of a step (here the snapshot of the first step cannot be written: its folder
// became a file) reaches the caller, and run.json still says how the run ended.
TEST(Cli, AFailedStepLeavesRunJsonSayingFailed) {
    const std::string out = test::tempDir("cli_failed");
    app::RunOptions o;
    o.scenePath = test::presetPath("hydrostatic");
    o.overrides = {"output.snapshot_every=1e-6"};
    o.steps = 5;
    o.backend = "cpu";
    o.outDir = out;
    o.quiet = true;
    app::Runner runner(o, loadScene(o.scenePath, o.overrides));
    fs::remove_all(out + "/snapshots");
    std::ofstream(out + "/snapshots") << "a file where the snapshots folder was\n";
    EXPECT_THROW(runner.run(), Error);
    const Json run = Json::parse(test::readText(out + "/run.json"));
    EXPECT_EQ(run.value("status", ""), "failed");
    EXPECT_NE(run.value("message", "").find("snapshot"), std::string::npos) << run.dump();
    EXPECT_EQ(run.value("steps", 0l), 1);
}

}  // namespace
