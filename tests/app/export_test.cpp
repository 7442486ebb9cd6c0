// Particle exports (--export vtu,ply): the files read back hold the simulation's particles bit for
// bit, in the layout the docs promise (a VTU parser and a PLY reader of their own, and assimp for
// the PLY); particles.pvd lists every frame with increasing times; a resumed run continues the
// series to the files an uninterrupted run writes; a bad --export value is a usage error.
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <assimp/scene.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <map>

#include "app/runner.h"
#include "sim/export/particle_export.h"
#include "sim/scene_loader.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace orilla;

namespace {

// A dam break of ~900 particles with a frame every 5 ms: a few steps per frame.
const std::vector<std::string> kOverrides = {"fluid.spacing=0.04", "output.fps=200"};
constexpr int kFps = 200;

std::string overrideFlags() {
    std::string s;
    for (const std::string& o : kOverrides) s += " --set " + o;
    return s;
}

std::string frameName(long k, const char* extension) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "particles_%05ld.%s", k, extension);
    return buf;
}

// The value of `name="..."` in an XML tag.
std::string attribute(const std::string& tag, const std::string& name) {
    const std::string key = " " + name + "=\"";
    const size_t at = tag.find(key);
    if (at == std::string::npos) return "";
    const size_t from = at + key.size();
    return tag.substr(from, tag.find('"', from) - from);
}

// A VTU as writeVtu writes it: the XML header's DataArrays, and the raw appended section.
struct Vtu {
    std::string header;  // everything before <AppendedData>
    std::map<std::string, std::string> arrayTags;  // Name -> the <DataArray .../> tag
    std::string raw;     // the bytes after "_"
    long points = -1, cells = -1;
    double time = -1;

    // An appended array: a UInt64 byte count, then the values.
    template <class T>
    std::vector<T> values(const std::string& name) const {
        const auto it = arrayTags.find(name);
        if (it == arrayTags.end()) {
            ADD_FAILURE() << "no array " << name;
            return {};
        }
        EXPECT_EQ(attribute(it->second, "format"), "appended") << name;
        const size_t offset = std::stoull(attribute(it->second, "offset"));
        uint64_t bytes = 0;
        if (offset + sizeof(bytes) > raw.size()) {
            ADD_FAILURE() << name << ": offset past the appended data";
            return {};
        }
        std::memcpy(&bytes, raw.data() + offset, sizeof(bytes));
        EXPECT_LE(offset + sizeof(bytes) + bytes, raw.size()) << name;
        EXPECT_EQ(bytes % sizeof(T), 0u) << name;
        std::vector<T> v(bytes / sizeof(T));
        std::memcpy(v.data(), raw.data() + offset + sizeof(bytes), v.size() * sizeof(T));
        return v;
    }
};

Vtu readVtu(const std::string& path) {
    const std::string text = test::readText(path);
    Vtu v;
    const std::string appended = "<AppendedData encoding=\"raw\">";
    const size_t a = text.find(appended);
    if (a == std::string::npos) {
        ADD_FAILURE() << path << ": no raw AppendedData";
        return v;
    }
    v.header = text.substr(0, a);
    const size_t underscore = text.find('_', a + appended.size());
    const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
    EXPECT_EQ(text.compare(text.size() - tail.size(), tail.size(), tail), 0) << path << ": its end";
    v.raw = text.substr(underscore + 1, text.size() - tail.size() - underscore - 1);
    for (size_t at = v.header.find("<DataArray"); at != std::string::npos;
         at = v.header.find("<DataArray", at + 1)) {
        const std::string tag = v.header.substr(at, v.header.find('>', at) - at + 1);
        v.arrayTags[attribute(tag, "Name")] = tag;
        if (attribute(tag, "Name") == "TimeValue") {
            const size_t from = at + tag.size();
            v.time = std::stod(v.header.substr(from, v.header.find('<', from) - from));
        }
    }
    const size_t piece = v.header.find("<Piece");
    if (piece != std::string::npos) {
        const std::string tag = v.header.substr(piece, v.header.find('>', piece) - piece + 1);
        v.points = std::stol(attribute(tag, "NumberOfPoints"));
        v.cells = std::stol(attribute(tag, "NumberOfCells"));
    }
    return v;
}

template <class T>
bool bitEqual(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// The simulation's host data in id order (state() and density() are in the internal order).
struct HostParticles {
    std::vector<Vec4> x, v;
    std::vector<float> rho, p;
};
HostParticles hostParticles(Simulation& sim) {
    const SimState s = sim.state();
    const std::vector<float> rho = sim.density();
    HostParticles h;
    const size_t n = s.x.size();
    h.x.resize(n);
    h.v.resize(n);
    h.rho.resize(n);
    h.p.resize(n);
    for (size_t i = 0; i < n; ++i) {
        h.x[s.id[i]] = s.x[i];
        h.v[s.id[i]] = s.v[i];
        h.rho[s.id[i]] = rho[i];
        h.p[s.id[i]] = s.p[i];
    }
    return h;
}

// The VTU of frame k against the simulation now: counts, the cells, and every array's values.
void checkVtu(const std::string& path, Simulation& sim) {
    SCOPED_TRACE(path);
    const Vtu vtu = readVtu(path);
    const HostParticles h = hostParticles(sim);
    const size_t n = h.x.size();
    EXPECT_NE(vtu.header.find("type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
                              "header_type=\"UInt64\""),
              std::string::npos);
    ASSERT_EQ(vtu.points, long(n));
    EXPECT_EQ(vtu.cells, long(n));
    EXPECT_EQ(vtu.time, sim.time());
    EXPECT_EQ(attribute(vtu.arrayTags.at("Points"), "type"), "Float32");
    EXPECT_EQ(attribute(vtu.arrayTags.at("Points"), "NumberOfComponents"), "3");
    const auto points = vtu.values<float>("Points");
    const auto velocity = vtu.values<float>("velocity");
    const auto density = vtu.values<float>("density");
    const auto pressure = vtu.values<float>("pressure");
    const auto id = vtu.values<uint32_t>("id");
    ASSERT_EQ(points.size(), 3 * n);
    ASSERT_EQ(velocity.size(), 3 * n);
    ASSERT_EQ(density.size(), n);
    ASSERT_EQ(pressure.size(), n);
    ASSERT_EQ(id.size(), n);
    size_t differing = 0;
    for (size_t i = 0; i < n; ++i) {
        const float* x = &points[3 * i];
        const float* v = &velocity[3 * i];
        const bool same = bitEqual(x[0], h.x[i].x) && bitEqual(x[1], h.x[i].y) && bitEqual(x[2], h.x[i].z) &&
                          bitEqual(v[0], h.v[i].x) && bitEqual(v[1], h.v[i].y) && bitEqual(v[2], h.v[i].z) &&
                          bitEqual(density[i], h.rho[i]) && bitEqual(pressure[i], h.p[i]) && id[i] == i;
        differing += !same;
    }
    EXPECT_EQ(differing, 0u);
    const auto connectivity = vtu.values<int64_t>("connectivity");
    const auto offsets = vtu.values<int64_t>("offsets");
    const auto types = vtu.values<uint8_t>("types");
    ASSERT_EQ(connectivity.size(), n);
    ASSERT_EQ(offsets.size(), n);
    ASSERT_EQ(types.size(), n);
    for (size_t i = 0; i < n; ++i) {
        ASSERT_EQ(connectivity[i], int64_t(i));
        ASSERT_EQ(offsets[i], int64_t(i + 1));
        ASSERT_EQ(types[i], 1);  // VTK_VERTEX
    }
}

// The PLY of frame k against the simulation now: through assimp (count, positions), then its own
// layout (the header, and x y z vx vy vz density pressure per vertex).
void checkPly(const std::string& path, Simulation& sim) {
    SCOPED_TRACE(path);
    const HostParticles h = hostParticles(sim);
    const size_t n = h.x.size();
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path, 0);
    ASSERT_TRUE(scene) << importer.GetErrorString();
    ASSERT_EQ(scene->mNumMeshes, 1u);
    const aiMesh* mesh = scene->mMeshes[0];
    ASSERT_EQ(mesh->mNumVertices, n);
    size_t differing = 0;
    for (size_t i = 0; i < n; ++i) {
        const aiVector3D& p = mesh->mVertices[i];
        differing += !(bitEqual(p.x, h.x[i].x) && bitEqual(p.y, h.x[i].y) && bitEqual(p.z, h.x[i].z));
    }
    EXPECT_EQ(differing, 0u) << "positions as assimp reads them";

    const std::string text = test::readText(path);
    char comment[128];
    std::snprintf(comment, sizeof(comment), "comment orilla particles: time %.17g s, step %ld\n", sim.time(),
                  sim.stepIndex());
    const std::string header = "ply\nformat binary_little_endian 1.0\n" + std::string(comment) +
                               "element vertex " + std::to_string(n) +
                               "\nproperty float x\nproperty float y\nproperty float z\n"
                               "property float vx\nproperty float vy\nproperty float vz\n"
                               "property float density\nproperty float pressure\nend_header\n";
    ASSERT_EQ(text.substr(0, header.size()), header);
    ASSERT_EQ(text.size(), header.size() + n * 8 * sizeof(float));
    differing = 0;
    for (size_t i = 0; i < n; ++i) {
        float r[8];
        std::memcpy(r, text.data() + header.size() + i * sizeof(r), sizeof(r));
        const float want[8] = {h.x[i].x, h.x[i].y, h.x[i].z, h.v[i].x, h.v[i].y, h.v[i].z, h.rho[i], h.p[i]};
        differing += std::memcmp(r, want, sizeof(r)) != 0;
    }
    EXPECT_EQ(differing, 0u) << "vertex records";
}

std::vector<PvdEntry> pvdEntries(const std::string& path) {
    const std::string text = test::readText(path);
    EXPECT_EQ(text.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\"", 0), 0u) << path;
    std::vector<PvdEntry> entries;
    for (size_t at = text.find("<DataSet"); at != std::string::npos; at = text.find("<DataSet", at + 1)) {
        const std::string tag = text.substr(at, text.find("/>", at) - at + 2);
        entries.push_back({std::stod(attribute(tag, "timestep")), attribute(tag, "file")});
    }
    return entries;
}

std::map<std::string, std::string> folderContents(const std::string& dir) {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::directory_iterator(dir))
        files[e.path().filename().string()] = test::readText(e.path().string());
    return files;
}

}  // namespace

// Every frame of a short run, read back while the simulation holds the state it was written from.
TEST(Export, FramesHoldTheSimulationsParticlesBitForBit) {
    const std::string out = test::tempDir("export_frames");
    app::RunOptions o;
    o.scenePath = test::presetPath("dam_break");
    o.overrides = kOverrides;
    o.steps = 14;
    o.outDir = out;
    o.quiet = true;
    o.exports.vtu = o.exports.ply = true;
    app::Runner runner(o, loadScene(o.scenePath, o.overrides));
    Simulation& sim = runner.simulation();
    const fs::path dir = fs::path(out) / "exports";
    long next = 0;
    bool moving = false;
    auto checkNewFrames = [&] {
        for (; fs::exists(dir / frameName(next, "vtu")); ++next) {
            EXPECT_GE(sim.time(), double(next) / kFps - 1e-9) << "frame " << next << " written early";
            checkVtu((dir / frameName(next, "vtu")).string(), sim);
            checkPly((dir / frameName(next, "ply")).string(), sim);
            for (const Vec4& v : sim.state().v) moving = moving || v.z != 0.f;
        }
    };
    checkNewFrames();
    EXPECT_EQ(next, 1) << "frame 0 at t = 0";
    for (bool more = true; more;) {
        more = runner.advance();
        checkNewFrames();
    }
    runner.finish();
    EXPECT_GE(next, 3) << "a few frames in " << sim.time() << " s";
    EXPECT_TRUE(moving) << "the velocities compared were all zero";
    // Nothing else was written: one .vtu and one .ply per frame, the collection, no temporary file.
    EXPECT_EQ(folderContents(dir.string()).size(), size_t(2 * next + 1));

    // The collection lists every frame once, in order, with its VTU's time, increasing.
    const std::vector<PvdEntry> pvd = pvdEntries((dir / "particles.pvd").string());
    ASSERT_EQ(long(pvd.size()), next);
    for (long k = 0; k < next; ++k) {
        EXPECT_EQ(pvd[k].file, frameName(k, "vtu"));
        EXPECT_EQ(pvd[k].time, readVtu((dir / pvd[k].file).string()).time) << pvd[k].file;
        if (k > 0) {
            EXPECT_GT(pvd[k].time, pvd[k - 1].time) << pvd[k].file;
        }
    }
    EXPECT_EQ(pvd[0].time, 0.0);
    EXPECT_EQ(readPvd((dir / "particles.pvd").string()).size(), pvd.size());
}

// --resume continues the numbering in the same folder, keeps the earlier frames as they were,
// drops frames of the abandoned continuation, and ends with the files of an uninterrupted run.
TEST(Export, ResumeContinuesTheSeries) {
    const std::string part = test::tempDir("export_part"), whole = test::tempDir("export_whole");
    const std::string run = "run " + test::presetPath("dam_break") + overrideFlags() +
                            " --quiet --export vtu,ply --export-boundary";
    std::string log;
    ASSERT_EQ(test::runOrilla(run + " --steps 8 --out " + part, &log), 0) << log;
    const std::string dir = part + "/exports";
    const auto before = folderContents(dir);
    const size_t framesBefore = pvdEntries(dir + "/particles.pvd").size();
    ASSERT_GE(framesBefore, 2u);
    // A frame of a continuation that never got its snapshot (a killed run): not part of the series.
    fs::copy_file(dir + "/" + frameName(0, "vtu"), dir + "/" + frameName(framesBefore + 40, "vtu"));
    ASSERT_EQ(test::runOrilla(run + " --steps 20 --resume " + part, &log), 0) << log;
    ASSERT_EQ(test::runOrilla(run + " --steps 20 --out " + whole, &log), 0) << log;

    const auto resumed = folderContents(dir);
    for (const auto& [name, bytes] : before)
        if (name != "particles.pvd" && name != "boundary.pvd") {
            ASSERT_TRUE(resumed.count(name)) << name << " was removed";
            EXPECT_TRUE(resumed.at(name) == bytes) << name << " changed";
        }
    EXPECT_FALSE(resumed.count(frameName(framesBefore + 40, "vtu")));
    const auto straight = folderContents(whole + "/exports");
    EXPECT_GT(straight.size(), before.size());
    ASSERT_EQ(resumed.size(), straight.size());
    for (const auto& [name, bytes] : straight) {
        ASSERT_TRUE(resumed.count(name)) << name;
        EXPECT_TRUE(resumed.at(name) == bytes) << name << " differs from the uninterrupted run's";
    }

    // The boundary samples: every sample of run.json's count, with its boundary's index.
    const Json info = Json::parse(test::readText(whole + "/run.json"));
    const Vtu boundary = readVtu(whole + "/exports/boundary_00001.vtu");
    EXPECT_EQ(boundary.points, info.at("boundary_particles").get<long>());
    EXPECT_EQ(boundary.values<float>("Points").size(), 3 * size_t(boundary.points));
    EXPECT_EQ(boundary.values<int32_t>("boundary_id").size(), size_t(boundary.points));
    EXPECT_EQ(pvdEntries(whole + "/exports/boundary.pvd").size(),
              pvdEntries(whole + "/exports/particles.pvd").size());
    const std::string ply = test::readText(whole + "/exports/boundary_00001.ply");
    EXPECT_NE(ply.find("property float vz\nproperty int boundary_id\nend_header\n"), std::string::npos);
    EXPECT_EQ(info.at("exports").at("fps").get<int>(), kFps);
}

TEST(Export, BadExportValuesAreUsageErrors) {
    const std::string out = test::tempDir("export_bad");
    const std::string run = "run " + test::presetPath("dam_break") + " --steps 1 --out " + out + "/run";
    std::string log;
    EXPECT_EQ(test::runOrilla(run + " --export vtu,obj", &log), 2);
    EXPECT_NE(log.find("orilla run: --export: unknown format 'obj'"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla(run + " --export", &log), 2);
    EXPECT_NE(log.find("--export: missing value"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla(run + " --export ,", &log), 2);
    EXPECT_NE(log.find("--export:"), std::string::npos) << log;
    EXPECT_EQ(test::runOrilla(run + " --export-boundary", &log), 2);
    EXPECT_NE(log.find("--export-boundary: needs --export"), std::string::npos) << log;
    EXPECT_FALSE(fs::exists(out + "/run"));
    ASSERT_EQ(test::runOrilla("run --help", &log), 0);
    EXPECT_NE(log.find("--export vtu,ply"), std::string::npos) << log;
}
