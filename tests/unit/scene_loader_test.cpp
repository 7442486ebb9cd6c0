// The scene loader accepts every preset and rejects malformed input with the file and the JSON
// pointer of the fault; --set overrides go through the same validation; the effective parameters
// (params.json) load back to the same scene.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sim/core/error.h"
#include "sim/scene_loader.h"
#include "sim/simulation.h"
#include "tests/support/test_support.h"

using namespace orilla;

namespace {

// The message of the Error that parsing `text` (as a file) throws; "" if it loads.
std::string errorOf(const std::string& text, const std::vector<std::string>& overrides = {}) {
    const std::string path = test::tempDir("loader") + "/scene.json";
    std::ofstream(path) << text;
    try {
        loadScene(path, overrides);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

const char* kMinimal = R"({
  "version": 1,
  "dimension": 2,
  "fluid": {"spacing": 0.01},
  "fluid_blocks": [{"min": [0, 0, 0], "max": [0.1, 0, 0.1]}],
  "boundaries": [{"type": "box", "min": [0, 0, 0], "max": [0.2, 0, 0.2]}]
})";

std::string withReplaced(const std::string& from, const std::string& to) {
    std::string s = kMinimal;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
}

TEST(SceneLoader, AcceptsEveryPreset) {
    for (const auto& entry : std::filesystem::directory_iterator(test::sourcePath("assets/scenes"))) {
        if (entry.path().extension() != ".json") continue;
        SCOPED_TRACE(entry.path().string());
        EXPECT_NO_THROW(loadScene(entry.path().string()));
    }
    const SceneDesc dam = test::loadPreset("dam_break");
    EXPECT_EQ(dam.dimension, 3);
    EXPECT_EQ(dam.boundary.method, BoundaryMethod::Akinci2012);
    EXPECT_EQ(test::loadPreset("martin_moyce").dimension, 2);
    EXPECT_EQ(test::loadPreset("paper").integrator.type, IntegratorType::ModakSotelino);
}

TEST(SceneLoader, MinimalSceneGetsTheDocumentedDefaults) {
    ASSERT_EQ(errorOf(kMinimal), "");
    const std::string path = test::tempDir("loader_min") + "/scene.json";
    std::ofstream(path) << kMinimal;
    const SceneDesc s = loadScene(path);
    EXPECT_EQ(s.solver.type, SolverType::Pcisph);
    EXPECT_FLOAT_EQ(s.solver.eta, 0.01f);
    EXPECT_EQ(s.solver.minIterations, 3);
    EXPECT_EQ(s.solver.maxIterations, 100);
    EXPECT_FLOAT_EQ(s.solver.relaxation, 0.5f);
    EXPECT_FLOAT_EQ(s.fluid.supportFactor, 2.4f);
    EXPECT_FLOAT_EQ(s.fluid.viscosityAlpha, 0.02f);
    EXPECT_FLOAT_EQ(s.boundary.spacing, 1.9f);
    EXPECT_FLOAT_EQ(s.boundary.radiusFactor, 2.f);
    EXPECT_FLOAT_EQ(s.integrator.beta1, 0.757f);
    EXPECT_FLOAT_EQ(s.integrator.beta2, 1.101f);
    EXPECT_EQ(s.boundaries[0].name, "boundary0");
}

TEST(SceneLoader, UnknownKeysNameFileAndPointerWithAHint) {
    const std::string e = errorOf(withReplaced(R"("spacing": 0.01)", R"("spacing": 0.01, "viscosty": 0.1)"));
    EXPECT_NE(e.find("scene.json: /fluid/viscosty: unknown key 'viscosty'"), std::string::npos) << e;
    EXPECT_NE(e.find("did you mean 'fluid.viscosity'"), std::string::npos) << e;
    const std::string e2 = errorOf(withReplaced(R"("type": "box")", R"("type": "box", "colour": 1)"));
    EXPECT_NE(e2.find("/boundaries/0/colour: unknown key"), std::string::npos) << e2;
    EXPECT_NE(errorOf(withReplaced(R"("version": 1,)", R"("version": 1, "solvr": {},)"))
                  .find(": /solvr: unknown key"),
              std::string::npos);
}

TEST(SceneLoader, BadValuesNameTheirLocation) {
    struct Bad {
        std::string from, to, expect;
    };
    const std::vector<Bad> cases = {
        {R"("spacing": 0.01)", R"("spacing": -0.01)", "/fluid/spacing: must be in (0, inf]"},
        {R"("spacing": 0.01)", R"("spacing": "small")", "/fluid/spacing: expected a number"},
        {R"("dimension": 2)", R"("dimension": 4)", "/dimension: must be in [2, 3]"},
        {R"("dimension": 2)", R"("dimension": 2.5)", "/dimension: expected an integer"},
        {R"("max": [0.1, 0, 0.1])", R"("max": [0.1, 0])", "/fluid_blocks/0/max: expected an array of 3"},
        {R"("max": [0.1, 0, 0.1])", R"("max": [-0.1, 0, 0.1])", "/fluid_blocks/0: max must exceed min"},
        {R"("type": "box")", R"("type": "sphere")", "/boundaries/0/type: unknown value 'sphere'"},
        {R"("version": 1)", R"("version": 7)", "/version: unsupported version 7"},
        {R"("version": 1,)", R"("version": 1, "solver": {"min_iterations": 9, "max_iterations": 4},)",
         "/solver/min_iterations: exceeds solver.max_iterations"},
        {R"("version": 1,)", R"("version": 1, "boundary": {"method": "sph_magic"},)",
         "/boundary/method: unknown value 'sph_magic'"},
        {R"("version": 1,)", R"("version": 1, "probes": [{"type": "pressure", "name": "a/b"}],)",
         "/probes/0/name: use letters"},
        {R"("version": 1,)", R"("version": 1, "search": {"wall_lanes": 3},)",
         "/search/wall_lanes: must be 0 (auto) or a power of two (1, 2, 4, 8, 16 or 32), got 3"},
        {R"("version": 1,)", R"("version": 1, "search": {"wall_lanes": 64},)",
         "/search/wall_lanes: must be in [0, 32]"},
    };
    for (const auto& c : cases) {
        const std::string e = errorOf(withReplaced(c.from, c.to));
        EXPECT_NE(e.find("scene.json: "), std::string::npos) << e;
        EXPECT_NE(e.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << e;
    }
}

TEST(SceneLoader, MalformedJsonAndMissingFiles) {
    const std::string e = errorOf("{\"version\": 1, \"fluid\": {\"spacing\": 0.01,}}");
    EXPECT_NE(e.find("scene.json: not valid JSON"), std::string::npos) << e;
    EXPECT_NE(e.find("line 1"), std::string::npos) << e;
    EXPECT_NE(errorOf("[1, 2]").find("a scene file holds one JSON object"), std::string::npos);
    try {
        loadScene("/nonexistent/scene.json");
        FAIL();
    } catch (const Error& err) {
        EXPECT_NE(std::string(err.what()).find("/nonexistent/scene.json: cannot open"), std::string::npos);
    }
}

TEST(SceneLoader, OverridesAreValidatedLikeTheFile) {
    EXPECT_EQ(errorOf(kMinimal, {"solver.eta=0.005", "boundaries.0.beta=0", "solver.type=wcsph"}), "");
    EXPECT_NE(errorOf(kMinimal, {"solver.eta=2"}).find("/solver/eta: must be in (0, 1]"), std::string::npos);
    EXPECT_NE(errorOf(kMinimal, {"boundaries.3.beta=0"}).find("not an index of that array"),
              std::string::npos);
    EXPECT_NE(errorOf(kMinimal, {"noequals"}).find("expected key=value"), std::string::npos);
    EXPECT_NE(errorOf(kMinimal, {"boundary.method=becker2008"}).find("/boundary/method"),
              std::string::npos);
    const std::string path = test::tempDir("loader_set") + "/scene.json";
    std::ofstream(path) << kMinimal;
    const SceneDesc s = loadScene(path, {"solver.eta=0.005", "boundaries.0.beta=0", "fluid.gravity=[0,0,-1]"});
    EXPECT_FLOAT_EQ(s.solver.eta, 0.005f);
    EXPECT_FLOAT_EQ(s.boundaries[0].beta, 0.f);
    EXPECT_FLOAT_EQ(s.fluid.gravity.z, -1.f);
}

TEST(SceneLoader, EffectiveParametersRoundTrip) {
    for (const char* preset : {"dam_break", "hydrostatic", "martin_moyce", "paper"}) {
        SCOPED_TRACE(preset);
        const SceneDesc s = test::loadPreset(preset, {"solver.eta=0.02"});
        const Json dumped = sceneToJson(s);
        const SceneDesc back = parseScene(dumped, "params.json");
        EXPECT_EQ(sceneToJson(back).dump(), dumped.dump());
        EXPECT_FLOAT_EQ(back.solver.eta, 0.02f);
        // Every table parameter is in the dump.
        for (const auto& e : sceneParamTable().entries) {
            const Json* node = &dumped;
            std::string key = e.key;
            size_t dot;
            while ((dot = key.find('.')) != std::string::npos) {
                node = &node->at(key.substr(0, dot));
                key = key.substr(dot + 1);
            }
            EXPECT_TRUE(node->contains(key)) << e.key;
        }
    }
}

// A scene with a domain round-trips too (its dump once carried a fluid block's mesh keys).
TEST(SceneLoader, DomainRoundTrips) {
    SceneDesc s = test::loadPreset("hydrostatic");
    s.domain = Box{Vec3{-0.1f, 0.f, -0.1f}, Vec3{0.7f, 0.f, 0.6f}};
    const SceneDesc back = parseScene(sceneToJson(s), "params.json");
    ASSERT_TRUE(back.domain.has_value());
    EXPECT_FLOAT_EQ(back.domain->max.z, 0.6f);
}

// A scene built in code is validated like a file (checkScene, called by Simulation): a choice
// without a name (only a cast makes one) or a missing one is an error naming the parameter, never
// a model's silent default.
TEST(SceneLoader, SceneBuiltInCodeIsValidatedLikeAFile) {
    SceneDesc s = test::loadPreset("hydrostatic");
    EXPECT_NO_THROW(checkScene(s));
    s.solver.type = static_cast<SolverType>(7);
    try {
        Simulation sim(s, Backend::Cpu);
        FAIL() << "a solver without a name was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("/solver/type"), std::string::npos) << e.what();
    }
    s = test::loadPreset("hydrostatic");
    s.boundary.pereaCordero.wallDensity = static_cast<WallDensity>(-1);  // not one of its choices
    EXPECT_THROW(checkScene(s), Error);
    s = test::loadPreset("hydrostatic");
    s.probes.push_back(ProbeDesc{});  // no type
    try {
        checkScene(s);
        FAIL() << "a probe without a type was accepted";
    } catch (const Error& e) {
        const std::string where = "/probes/" + std::to_string(s.probes.size() - 1) + "/type";
        EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    }
    s = test::loadPreset("hydrostatic");
    s.solver.eta = -1;
    EXPECT_THROW(checkScene(s), Error);
}

// The table reads and writes every choice by the names of its enum (EnumNames, scene.h): each
// name sets a value that is written back as the same name, and the choices are exactly the names.
TEST(Params, ChoicesReadAndWriteTheirEnumsByName) {
    SceneDesc scene;
    FluidBlock block;
    BoundaryDesc boundary;
    ProbeDesc probe;
    const std::pair<const ParamTable*, void*> tables[] = {{&sceneParamTable(), &scene},
                                                          {&fluidBlockParamTable(), &block},
                                                          {&boundaryParamTable(), &boundary},
                                                          {&probeParamTable(), &probe}};
    int choices = 0;
    for (const auto& [table, object] : tables)
        for (const ParamInfo& e : table->entries) {
            if (e.kind != ParamKind::Choice) continue;
            ASSERT_FALSE(e.choices.empty()) << e.key;
            for (const std::string& name : e.choices) {
                e.assign(object, Json(name), e.key);
                EXPECT_EQ(e.get(object), Json(name)) << e.key;
            }
            EXPECT_THROW(e.assign(object, Json("no_such_choice"), e.key), Error) << e.key;
            ++choices;
        }
    EXPECT_GE(choices, 30);
    const ParamInfo* wall = sceneParamTable().find("boundary.perea_cordero.wall_density");
    ASSERT_NE(wall, nullptr);
    EXPECT_EQ(wall->choices, (std::vector<std::string>{"kernel_fraction", "calibrated_fraction",
                                                       "renormalise", "sample_volume", "ghost", "none"}));
    try {
        wall->assign(&scene, Json("mirror"), "scene.json: /boundary/perea_cordero/wall_density");
        FAIL() << "an unknown wall density was accepted";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()),
                  "scene.json: /boundary/perea_cordero/wall_density: unknown value 'mirror' (expected one "
                  "of: kernel_fraction, calibrated_fraction, renormalise, sample_volume, ghost, none)");
    }
}

// Every parameter has a group and a label (the ImGui panel and help listings draw the table).
TEST(Params, EveryEntryHasAGroupAndALabel) {
    for (const ParamTable* table :
         {&sceneParamTable(), &fluidBlockParamTable(), &boundaryParamTable(), &probeParamTable()})
        for (const ParamInfo& e : table->entries) {
            EXPECT_FALSE(e.group.empty()) << e.key;
            EXPECT_FALSE(e.label.empty()) << e.key;
        }
    EXPECT_EQ(sceneParamTable().find("boundary.perea_cordero.theta_min")->group, "Boundary: Perea-Cordero");
    EXPECT_EQ(sceneParamTable().find("boundary.perea_cordero.theta_min")->label, "θ_min");
}

}  // namespace

// The look of a rendered frame (render.*, boundaries[i].draw and color): read through the
// parameter table, written to params.json, and its errors name the file and the field.
TEST(SceneLoader, RenderLookKeysAreCheckedAndRoundTrip) {
    const std::string path = test::tempDir("loader_look") + "/scene.json";
    std::ofstream(path) << kMinimal << "\n";
    const SceneDesc s = loadScene(
        path, {"render.boundaries=glass", "render.wall_color=[0.2,0.3,0.4]",
               "render.light_direction=[0,-1,1]", "boundaries.0.draw=samples", "boundaries.0.color=[1,0,0]"});
    EXPECT_EQ(s.render.boundaries, BoundaryDraw::Glass);
    EXPECT_FLOAT_EQ(s.render.wallColor.y, 0.3f);
    ASSERT_TRUE(s.render.lightDirection.has_value());
    EXPECT_EQ(drawStyleOf(s.render, s.boundaries[0]), BoundaryDraw::Samples);
    ASSERT_TRUE(s.boundaries[0].color.has_value());
    const SceneDesc back = parseScene(sceneToJson(s), "params.json");
    EXPECT_EQ(back.render.boundaries, BoundaryDraw::Glass);
    EXPECT_EQ(back.boundaries[0].draw, BoundaryDraw::Samples);
    EXPECT_FLOAT_EQ(back.boundaries[0].color->x, 1.f);
    EXPECT_FLOAT_EQ(back.render.lightDirection->z, 1.f);
    const SceneDesc plain = loadScene(path);
    EXPECT_EQ(drawStyleOf(plain.render, plain.boundaries[0]), BoundaryDraw::Triangles);  // the default
    EXPECT_FALSE(plain.render.lightDirection.has_value());
    for (const auto& [set, message] : std::vector<std::pair<std::string, std::string>>{
             {"render.wall_color=[2,0,0]", "/render/wall_color/0: a colour component must be in [0, 1]"},
             {"render.background=[0,-0.1,0]", "/render/background/1: a colour component must be in [0, 1]"},
             {"boundaries.0.color=[0,0,1.5]", "/boundaries/0/color/2: a colour component must be in [0, 1]"},
             {"render.light_direction=[0,0,0]", "/render/light_direction: a direction of length zero"},
             {"render.boundaries=wire", "/render/boundaries: unknown value 'wire'"},
             {"boundaries.0.draw=glas", "/boundaries/0/draw: unknown value 'glas'"},
             {"render.glass_opacity=2", "/render/glass_opacity: must be in [0, 1]"},
             {"render.water_color=[0,0,2]", "/render/water_color/2: a colour component must be in [0, 1]"},
             {"render.absorption=[1,-1,0]", "/render/absorption/1: an absorption coefficient must be finite and >= 0"},
             {"render.spray=1.5", "/render/spray: must be in [0, 1]"},
         }) {
        const std::string e = errorOf(kMinimal, {set});
        EXPECT_NE(e.find("scene.json: " + message), std::string::npos) << set << ": " << e;
    }
}
