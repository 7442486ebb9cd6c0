#include "sim/scene_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "sim/core/error.h"
#include "sim/mesh/mesh.h"

namespace orilla {

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) {
    throw Error(where + ": " + what);
}

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path + ": cannot open the scene file");
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

template <class T>
void readArray(const Json& doc, const char* key, const ParamTable& table, std::vector<T>& out,
               const std::string& source) {
    if (!doc.contains(key)) return;
    const Json& arr = doc.at(key);
    const std::string where = std::string("/") + key;
    if (!arr.is_array()) fail(source + ": " + where, "expected an array");
    for (size_t i = 0; i < arr.size(); ++i) {
        T item;
        readObject(arr[i], table, &item, source, where + "/" + std::to_string(i));
        out.push_back(item);
    }
}

// camera.keyframes (and a view's keyframes): [{"time": t, target/distance/azimuth/elevation/fov}],
// each field checked by the camera's own table entry (the same ranges as camera.*), except the
// azimuth: any finite angle, so that a path can turn more than once.
std::vector<CameraKeyframe> readCameraKeyframes(const Json& arr, const std::string& src, const std::string& ptr) {
    if (!arr.is_array()) fail(src + ": " + ptr, "expected an array of keys {\"time\": t, ...}");
    const ParamTable& table = sceneParamTable();
    std::vector<CameraKeyframe> out;
    for (size_t i = 0; i < arr.size(); ++i) {
        const std::string at = ptr + "/" + std::to_string(i);
        const Json& k = arr[i];
        if (!k.is_object()) fail(src + ": " + at, "expected an object {\"time\": t, ...}");
        if (!k.contains("time")) fail(src + ": " + at + "/time", "missing (the key's simulated time [s])");
        CameraKeyframe key;
        SceneDesc tmp;
        for (auto it = k.begin(); it != k.end(); ++it) {
            const std::string& name = it.key();
            const Json& v = it.value();
            const std::string where = src + ": " + at + "/" + name;
            if (name == "time" || name == "azimuth") {
                if (!v.is_number() || !std::isfinite(v.get<double>()))
                    fail(where, "expected a finite number, got " + v.dump());
                if (name == "azimuth") {
                    key.azimuth = v.get<float>();
                    continue;
                }
                key.time = v.get<double>();
                if (key.time < 0) fail(where, "must be >= 0, got " + v.dump());
                if (i > 0 && !(key.time > out.back().time))
                    fail(where, "must exceed the previous key's time (" + Json(out.back().time).dump() +
                                    "): times strictly increase");
            } else if (name == "target" || name == "distance" || name == "elevation" || name == "fov") {
                table.find("camera." + name)->assign(&tmp, v, where);
                if (name == "target") key.target = tmp.camera.target;
                if (name == "distance") key.distance = tmp.camera.distance;
                if (name == "elevation") key.elevation = tmp.camera.elevation;
                if (name == "fov") key.fov = tmp.camera.fov;
            } else {
                fail(where, "unknown key '" + name +
                                "' (a key holds time and any of target, distance, azimuth, elevation, fov)");
            }
        }
        out.push_back(key);
    }
    return out;
}

Json cameraKeyframesToJson(const std::vector<CameraKeyframe>& keys) {
    const ParamTable& table = sceneParamTable();
    Json out = Json::array();
    for (const CameraKeyframe& k : keys) {
        SceneDesc tmp;  // through the table's writers: floats in their shortest decimal form
        Json j = Json::object();
        j["time"] = k.time;
        auto put = [&](const char* name, bool has, auto set) {
            if (!has) return;
            set(tmp.camera);
            j[name] = table.find(std::string("camera.") + name)->get(&tmp);
        };
        put("target", k.target.has_value(), [&](CameraDesc& c) { c.target = *k.target; });
        put("distance", k.distance.has_value(), [&](CameraDesc& c) { c.distance = *k.distance; });
        put("azimuth", k.azimuth.has_value(), [&](CameraDesc& c) { c.azimuth = *k.azimuth; });
        put("elevation", k.elevation.has_value(), [&](CameraDesc& c) { c.elevation = *k.elevation; });
        put("fov", k.fov.has_value(), [&](CameraDesc& c) { c.fov = *k.fov; });
        out.push_back(j);
    }
    return out;
}

// views: [{"name": N, any camera.* key (target, distance, ...: the scene camera's where left
// out), "keyframes": [...]}].
std::vector<ViewDesc> readViews(const Json& arr, const CameraDesc& sceneCamera, const std::string& src) {
    if (!arr.is_array()) fail(src + ": /views", "expected an array of views {\"name\": ..., camera keys}");
    const ParamTable& table = sceneParamTable();
    std::vector<ViewDesc> out;
    std::set<std::string> names;
    for (size_t i = 0; i < arr.size(); ++i) {
        const std::string at = "/views/" + std::to_string(i);
        const Json& v = arr[i];
        if (!v.is_object()) fail(src + ": " + at, "expected an object {\"name\": ..., camera keys}");
        if (!v.contains("name") || !v["name"].is_string() || v["name"].get<std::string>().empty())
            fail(src + ": " + at + "/name", "missing (a non-empty string: the view's folder and video suffix)");
        ViewDesc view;
        view.name = v["name"].get<std::string>();
        for (char c : view.name)
            if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
                fail(src + ": " + at + "/name", "use letters, digits, '_', '-' or '.' (it is a folder name)");
        if (view.name == "." || view.name == "..")
            fail(src + ": " + at + "/name", "'" + view.name + "' is not a folder name");
        if (!names.insert(view.name).second)
            fail(src + ": " + at + "/name", "duplicate name '" + view.name + "'");
        SceneDesc tmp;
        tmp.camera = sceneCamera;
        tmp.camera.keyframes.clear();
        for (auto it = v.begin(); it != v.end(); ++it) {
            const std::string& name = it.key();
            const std::string where = src + ": " + at + "/" + name;
            if (name == "name") continue;
            if (name == "keyframes") {
                tmp.camera.keyframes = readCameraKeyframes(it.value(), src, at + "/keyframes");
            } else if (const ParamInfo* p = table.find("camera." + name)) {
                p->assign(&tmp, it.value(), where);
            } else {
                fail(where, "unknown key '" + name +
                                "' (a view holds name, keyframes and the camera's keys: target, distance, "
                                "azimuth, elevation, fov, orbit_speed)");
            }
        }
        view.camera = tmp.camera;
        out.push_back(view);
    }
    return out;
}

bool boxValid(const Box& b, int dimension) {
    return b.max.x > b.min.x && b.max.z > b.min.z && (dimension == 2 || b.max.y > b.min.y);
}

// Motion and rigid bodies (docs/bodies.md): keys of one kind of motion only where that kind is
// chosen, axes of non-zero length, and a dynamic body with a positive density or mass.
void validateMotion(const SceneDesc& s, size_t i, const std::string& src) {
    const BoundaryDesc& b = s.boundaries[i];
    const MotionDesc& m = b.motion;
    const std::string ptr = src + ": /boundaries/" + std::to_string(i);
    const MotionDesc none;
    auto unused = [&](bool set, const char* key, const char* kind) {
        if (set) fail(ptr + "/motion/" + key, std::string("only for motion type ") + kind);
    };
    const bool sinusoidal = m.type == MotionType::Sinusoidal, keyframes = m.type == MotionType::Keyframes;
    unused(!sinusoidal && m.amplitude != none.amplitude, "amplitude", "sinusoidal");
    unused(!sinusoidal && m.frequency != none.frequency, "frequency", "sinusoidal");
    unused(!sinusoidal && m.phase != none.phase, "phase", "sinusoidal");
    unused(!sinusoidal && m.angleAmplitude != none.angleAmplitude, "angle_amplitude", "sinusoidal");
    unused(!sinusoidal && (m.axis.x != 1.f || m.axis.y != 0.f || m.axis.z != 0.f), "axis", "sinusoidal");
    unused(!keyframes && !m.keyframes.empty(), "keyframes", "keyframes");
    unused(m.type != MotionType::Constant && length2(m.angularVelocity) > 0.f, "angular_velocity",
           "constant");
    if (m.type != MotionType::Constant && length2(b.velocity) > 0.f)
        fail(ptr + "/velocity", "only for motion type constant (the motion gives the velocity)");
    if (sinusoidal && length2(m.axis) == 0.f) fail(ptr + "/motion/axis", "an axis of length zero");
    const bool turns = (sinusoidal && m.angleAmplitude != 0.f) || keyframes;
    if (turns && length2(m.rotationAxis) == 0.f)
        fail(ptr + "/motion/rotation_axis", "an axis of length zero");
    if (sinusoidal && m.frequency <= 0.f)
        fail(ptr + "/motion/frequency", "a sinusoidal motion needs a frequency above 0");
    if (keyframes) {
        if (m.keyframes.empty())
            fail(ptr + "/motion/keyframes", "missing (a keyframes motion needs at least one keyframe)");
        for (size_t k = 1; k < m.keyframes.size(); ++k)
            if (!(m.keyframes[k].time > m.keyframes[k - 1].time))
                fail(ptr + "/motion/keyframes/" + std::to_string(k) + "/time",
                     "keyframe times must increase");
    }
    if (s.dimension == 2) {
        // The x-z plane: rotations about y only.
        if (m.angularVelocity.x != 0.f || m.angularVelocity.z != 0.f)
            fail(ptr + "/motion/angular_velocity", "a 2-D scene turns about y only ([0, w, 0])");
        if (turns && (m.rotationAxis.x != 0.f || m.rotationAxis.z != 0.f))
            fail(ptr + "/motion/rotation_axis", "a 2-D scene turns about y only ([0, 1, 0])");
    }
    if (!b.dynamic) {
        if (b.density) fail(ptr + "/density", "only for a dynamic body (dynamic: true)");
        if (b.mass) fail(ptr + "/mass", "only for a dynamic body (dynamic: true)");
        if (!b.fixed.empty()) fail(ptr + "/fixed", "only for a dynamic body (dynamic: true)");
        return;
    }
    if (b.orientation != Orientation::Outside)
        fail(ptr + "/dynamic", "a dynamic body is an obstacle (orientation: outside)");
    if (m.type != MotionType::Constant)
        fail(ptr + "/motion/type", "a dynamic body's motion comes from the fluid (constant: its "
                                   "initial velocity and angular_velocity)");
    if (m.pivot) fail(ptr + "/motion/pivot", "a dynamic body turns about its centre of mass");
    if (!b.density && !b.mass) fail(ptr + "/dynamic", "a dynamic body needs a density or a mass");
    if (b.density && b.mass) fail(ptr + "/mass", "give a density or a mass, not both");
    if (b.mass && !(*b.mass > 0.f)) fail(ptr + "/mass", "a dynamic body needs a mass above 0");
    if (b.density && !(*b.density > 0.f)) fail(ptr + "/density", "a dynamic body needs a density above 0");
}

// motion.keyframes: an array of {"time": s, "position": [x, y, z], "angle": deg}, read here (the
// parameter table holds scalars and vectors) and taken out of the entry before the table reads it.
std::vector<Keyframe> readKeyframes(const Json& item, const std::string& where) {
    std::vector<Keyframe> out;
    if (!item.is_array()) fail(where, "expected an array of {\"time\", \"position\", \"angle\"}");
    for (size_t k = 0; k < item.size(); ++k) {
        const Json& e = item[k];
        const std::string at = where + "/" + std::to_string(k);
        if (!e.is_object()) fail(at, "expected {\"time\": s, \"position\": [x, y, z], \"angle\": deg}");
        Keyframe f;
        for (auto it = e.begin(); it != e.end(); ++it) {
            const std::string& key = it.key();
            const Json& v = it.value();
            auto number = [&](const std::string& w) {
                if (!v.is_number() || !std::isfinite(v.get<double>())) fail(w, "expected a finite number");
                return v.get<double>();
            };
            if (key == "time") f.time = number(at + "/time");
            else if (key == "angle") f.angle = static_cast<float>(number(at + "/angle"));
            else if (key == "position") {
                if (!v.is_array() || v.size() != 3) fail(at + "/position", "expected an array of 3 numbers");
                float c[3];
                for (int a = 0; a < 3; ++a) {
                    if (!v[a].is_number() || !std::isfinite(v[a].get<double>()))
                        fail(at + "/position/" + std::to_string(a), "expected a finite number");
                    c[a] = v[a].get<float>();
                }
                f.position = Vec3{c[0], c[1], c[2]};
            } else {
                fail(at + "/" + key, "unknown key '" + key + "' (a keyframe has time, position, angle)");
            }
        }
        if (!e.contains("time")) fail(at + "/time", "missing");
        out.push_back(f);
    }
    return out;
}

void validate(SceneDesc& s, const std::string& src) {
    auto at = [&](const std::string& ptr) { return src + ": " + ptr; };
    if (s.fluidBlocks.empty()) fail(at("/fluid_blocks"), "a scene needs at least one fluid block");
    for (size_t i = 0; i < s.fluidBlocks.size(); ++i)
        if (s.fluidBlocks[i].mesh.empty() && !boxValid(s.fluidBlocks[i].box, s.dimension))
            fail(at("/fluid_blocks/" + std::to_string(i)), "max must exceed min on every axis");
    std::set<std::string> names;
    for (size_t i = 0; i < s.boundaries.size(); ++i) {
        BoundaryDesc& b = s.boundaries[i];
        const std::string ptr = "/boundaries/" + std::to_string(i);
        if (b.mesh.empty() && !boxValid(b.box, s.dimension)) fail(at(ptr), "max must exceed min on every axis");
        if (b.name.empty()) b.name = "boundary" + std::to_string(i);
        if (!names.insert(b.name).second) fail(at(ptr + "/name"), "duplicate name '" + b.name + "'");
        if (b.faces.empty()) fail(at(ptr + "/faces"), "a boundary needs at least one face");
        switch (b.bc.type) {
            case ConditionType::Dirichlet:
                if (b.bc.gamma != 0.f || b.bc.sigma != 1.f)
                    fail(at(ptr + "/bc"), "a dirichlet condition has gamma 0 and sigma 1");
                break;
            case ConditionType::Neumann:
                if (b.bc.gamma != 1.f || b.bc.sigma != 0.f)
                    fail(at(ptr + "/bc"), "a neumann condition has gamma 1 and sigma 0");
                break;
            case ConditionType::Robin:
                if (b.bc.gamma == 0.f && b.bc.sigma == 0.f)
                    fail(at(ptr + "/bc"), "a robin condition needs gamma or sigma non-zero");
                break;
        }
    }
    for (size_t i = 0; i < s.boundaries.size(); ++i) validateMotion(s, i, src);
    if (s.search.wallLanes & (s.search.wallLanes - 1))
        fail(at("/search/wall_lanes"), "must be 0 (auto) or a power of two (1, 2, 4, 8, 16 or 32), got " +
                                           std::to_string(s.search.wallLanes));
    names.clear();
    for (size_t i = 0; i < s.probes.size(); ++i) {
        ProbeDesc& p = s.probes[i];
        const std::string ptr = "/probes/" + std::to_string(i);
        if (!p.type) fail(at(ptr + "/type"), "missing (one of " + enumNameList<ProbeType>() + ")");
        if (p.name.empty()) p.name = enumName(*p.type) + std::to_string(i);
        for (char c : p.name)
            if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
                fail(at(ptr + "/name"), "use letters, digits, '_', '-' or '.' (it is a file name)");
        if (!names.insert(p.name).second) fail(at(ptr + "/name"), "duplicate name '" + p.name + "'");
        if ((p.type == ProbeType::WallProfile || p.type == ProbeType::WallForce) && !(p.halfWidth > 0.f))
            fail(at(ptr + "/half_width"),
                 std::string("a ") + enumName(*p.type) + " needs the half-width of its wall patch (> 0)");
    }
    // Colours are linear RGB in [0, 1]; a light needs a direction.
    auto checkColor = [&](Vec3 c, const std::string& ptr) {
        for (int a = 0; a < 3; ++a)
            if (!(component(c, a) >= 0.f && component(c, a) <= 1.f))
                fail(at(ptr + "/" + std::to_string(a)), "a colour component must be in [0, 1]");
    };
    checkColor(s.render.wallColor, "/render/wall_color");
    checkColor(s.render.background, "/render/background");
    checkColor(s.render.waterColor, "/render/water_color");
    for (int a = 0; a < 3; ++a)
        if (!(component(s.render.absorption, a) >= 0.f && std::isfinite(component(s.render.absorption, a))))
            fail(at("/render/absorption/" + std::to_string(a)), "an absorption coefficient must be finite and >= 0");
    for (size_t i = 0; i < s.boundaries.size(); ++i)
        if (s.boundaries[i].color)
            checkColor(*s.boundaries[i].color, "/boundaries/" + std::to_string(i) + "/color");
    if (s.render.lightDirection && length2(*s.render.lightDirection) == 0.f)
        fail(at("/render/light_direction"), "a direction of length zero");
    if (s.solver.minIterations > s.solver.maxIterations)
        fail(at("/solver/min_iterations"), "exceeds solver.max_iterations");
    if (s.domain && !boxValid(*s.domain, s.dimension))
        fail(at("/domain"), "max must exceed min on every axis");
    if (s.boundary.reading != Reading::Default && s.boundary.method != BoundaryMethod::PereaCordero)
        fail(at("/boundary/reading"),
             std::string("the ") + enumName(s.boundary.method) + " model has no other reading");
    // Impossible sizes are user errors, not out-of-memory crashes.
    double particles = 0;
    for (const auto& b : s.fluidBlocks) {
        const Vec3 e = b.box.max - b.box.min;
        const double cells = (e.x / s.fluid.spacing) * (e.z / s.fluid.spacing) *
                             (s.dimension == 3 ? e.y / s.fluid.spacing : 1.0);
        particles += cells;
    }
    if (particles > 2e8)
        fail(at("/fluid/spacing"), "the fluid blocks would hold about " +
                                       std::to_string(static_cast<long long>(particles)) +
                                       " particles (limit 2e8)");
    if (particles < 1) fail(at("/fluid/spacing"), "larger than the fluid blocks: no particles");
}

// ---------------------------------------------------------------------------------------------
// Mesh boundaries and fluid blocks (docs/meshes.md): the path is resolved against the
// scene file's folder, the mesh imported once (mesh::loadMesh caches it for BoundarySet) and its
// transformed bounding box becomes the entry's box (domain bounds, column height). The box keys
// of a box and the mesh keys of a mesh are exclusive.
// A file named in scene `src`, relative to its folder: absolute, so that params.json (written
// elsewhere) finds it too.
std::string resolveAgainstScene(const std::string& src, const std::string& file) {
    namespace fs = std::filesystem;
    const fs::path p(file);
    std::error_code ec;
    const fs::path full = p.is_absolute() ? p : fs::absolute(fs::path(src).parent_path() / p, ec);
    return full.lexically_normal().string();
}

// render.environment: resolved like a mesh, and it must exist (the renderer decodes it).
void resolveEnvironment(SceneDesc& s, const std::string& src) {
    std::string& file = s.render.environment;
    if (file.empty()) return;
    file = resolveAgainstScene(src, file);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        fail(src + ": /render/environment", "no such image file '" + file + "'");
}

void resolveMeshes(SceneDesc& s, const Json& doc, const std::string& src) {
    auto resolve = [&](const std::string& file) { return resolveAgainstScene(src, file); };
    auto exclusive = [&](const char* array, size_t i, bool isMesh,
                         std::initializer_list<const char*> boxKeys) {
        const std::string ptr = src + ": /" + array + "/" + std::to_string(i);
        if (!doc.contains(array) || !doc[array].is_array() || i >= doc[array].size()) return;
        const Json& item = doc[array][i];
        for (const char* k : boxKeys)
            if (isMesh && item.contains(k))
                fail(ptr + "/" + k, "a mesh entry takes its bounds from the mesh");
        for (const char* k : {"mesh", "transform", "sides"})
            if (!isMesh && item.contains(k))
                fail(ptr + "/" + k, std::string("only for a mesh") +
                                        (std::string(array) == "boundaries" ? " (type: mesh)" : ""));
    };
    auto load = [&](const std::string& ptr, std::string& file, const MeshTransform& t) {
        if (s.dimension != 3) fail(src + ": " + ptr, "meshes need a 3-D scene (dimension 3)");
        file = resolve(file);
        try {
            auto m = mesh::loadMesh(file, t);
            return Box{m->report.min, m->report.max};
        } catch (const Error& e) {
            fail(src + ": " + ptr, e.what());
        }
    };
    for (size_t i = 0; i < s.boundaries.size(); ++i) {
        BoundaryDesc& b = s.boundaries[i];
        const std::string ptr = "/boundaries/" + std::to_string(i);
        const bool isMesh = b.type == BoundaryShape::Mesh;
        exclusive("boundaries", i, isMesh, {"min", "max", "faces"});
        if (!isMesh) continue;
        if (b.mesh.empty()) fail(src + ": " + ptr + "/mesh", "missing (the mesh file)");
        b.box = load(ptr + "/mesh", b.mesh, b.transform);
    }
    for (size_t i = 0; i < s.fluidBlocks.size(); ++i) {
        FluidBlock& f = s.fluidBlocks[i];
        const std::string ptr = "/fluid_blocks/" + std::to_string(i);
        const bool isMesh = !f.mesh.empty();
        exclusive("fluid_blocks", i, isMesh, {"min", "max"});
        if (isMesh) f.box = load(ptr + "/mesh", f.mesh, f.transform);
    }
}

}  // namespace

// The paper as printed (boundary.reading=paper_literal: the paper_literal column of
// docs/scene-format.md, "boundary.perea_cordero").
void applyPaperLiteralReading(BoundaryMethodParams& b) {
    PereaCorderoParams& p = b.pereaCordero;
    p.interactionTest = InteractionTest::ThetaOnly;
    p.slipForm = SlipForm::AsPrinted;
    p.slipSet = SlipSet::Interacting;
    p.velocityEstimate = VelocityEstimate::AsPrinted;
    p.positionForm = PositionForm::AdvanceRate;
    p.eq20Dt = false;
    p.eq20Form = Eq20Form::Magnitude;
    p.pressureRestriction = PressureConsumer::Replace;
    p.densityRestriction = DensityConsumer::Carry;
    p.collisionRadius = CollisionRadius::Lambda;
    p.wallDensity = WallDensity::None;
    p.solverContact = false;
    p.wallForce = WallForce::None;
    p.contactBand = 0.f;
    p.contactSurface = WallGeometry::Samples;
    b.sampleOffset = 0.f;
}

void applyOverride(Json& doc, const std::string& assignment) {
    const size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
        throw Error("--set " + assignment + ": expected key=value (e.g. solver.eta=0.005)");
    const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
    Json value;
    try {
        value = Json::parse(text);
    } catch (const std::exception&) {
        value = text;  // a bare word is a string: --set solver.type=wcsph
    }
    Json* node = &doc;
    std::string rest = key;
    for (;;) {
        const size_t dot = rest.find('.');
        const std::string part = rest.substr(0, dot);
        const bool last = dot == std::string::npos;
        if (node->is_array()) {
            char* end = nullptr;
            const long idx = std::strtol(part.c_str(), &end, 10);
            if (*end || idx < 0 || static_cast<size_t>(idx) >= node->size())
                throw Error("--set " + key + ": '" + part + "' is not an index of that array (" +
                            std::to_string(node->size()) + " entries)");
            node = &(*node)[static_cast<size_t>(idx)];
        } else {
            if (node->is_null()) *node = Json::object();  // a section the file leaves out
            if (!node->is_object()) throw Error("--set " + key + ": '" + part + "' is not a section");
            node = &(*node)[part];
        }
        if (last) break;
        rest = rest.substr(dot + 1);
    }
    *node = value;
}

SceneDesc parseScene(Json doc, const std::string& source,
                     const std::vector<std::string>& overrides) {
    for (const auto& o : overrides) applyOverride(doc, o);
    if (!doc.is_object()) fail(source, "a scene file holds one JSON object");
    SceneDesc s;
    s.sourcePath = source;
    if (!doc.contains("version")) fail(source + ": /version", "missing (this build reads version 1)");
    if (!doc["version"].is_number_integer() || doc["version"].get<int>() != kSceneVersion)
        fail(source + ": /version", "unsupported version " + doc["version"].dump() +
                                        " (this build reads version 1)");
    Json scalars = Json::object();
    for (auto it = doc.begin(); it != doc.end(); ++it) {
        const std::string& k = it.key();
        if (k == "version" || k == "fluid_blocks" || k == "boundaries" || k == "probes" || k == "views")
            continue;
        if (k == "domain") {
            const Json& d = it.value();
            const std::string where = source + ": /domain";
            if (!d.is_object() || d.size() != 2 || !d.contains("min") || !d.contains("max"))
                fail(where, "expected {\"min\": [x, y, z], \"max\": [x, y, z]}");
            FluidBlock tmp;  // the same min/max reader as a block's
            readObject(d, fluidBlockParamTable(), &tmp, source, "/domain");
            s.domain = tmp.box;
            continue;
        }
        scalars[k] = it.value();
    }
    // A reading is a preset of switches: it sets their defaults, and switches the scene (or
    // --set) names explicitly still win. (A bad reading is the table's error below.)
    if (scalars.contains("boundary") && scalars["boundary"].is_object()) {
        const Json reading = scalars["boundary"].value("reading", Json());
        if (reading.is_string() && enumFromName<Reading>(reading.get<std::string>()) == Reading::PaperLiteral)
            applyPaperLiteralReading(s.boundary);
    }
    // The camera path is read apart from the camera's scalars (an array is no table entry).
    Json cameraKeys;
    if (scalars.contains("camera") && scalars["camera"].is_object() && scalars["camera"].contains("keyframes")) {
        cameraKeys = scalars["camera"]["keyframes"];
        scalars["camera"].erase("keyframes");
    }
    readObject(scalars, sceneParamTable(), &s, source, "");
    if (!cameraKeys.is_null()) s.camera.keyframes = readCameraKeyframes(cameraKeys, source, "/camera/keyframes");
    if (doc.contains("views")) s.views = readViews(doc["views"], s.camera, source);
    readArray(doc, "fluid_blocks", fluidBlockParamTable(), s.fluidBlocks, source);
    // motion.keyframes are not table entries: read them aside.
    std::vector<std::vector<Keyframe>> keyframes;
    if (doc.contains("boundaries") && doc["boundaries"].is_array()) {
        Json& arr = doc["boundaries"];
        for (size_t i = 0; i < arr.size(); ++i) {
            keyframes.emplace_back();
            Json& item = arr[i];
            if (!item.is_object() || !item.contains("motion") || !item["motion"].is_object() ||
                !item["motion"].contains("keyframes"))
                continue;
            keyframes.back() = readKeyframes(item["motion"]["keyframes"],
                                             source + ": /boundaries/" + std::to_string(i) +
                                                 "/motion/keyframes");
            item["motion"].erase("keyframes");
        }
    }
    readArray(doc, "boundaries", boundaryParamTable(), s.boundaries, source);
    for (size_t i = 0; i < s.boundaries.size() && i < keyframes.size(); ++i)
        s.boundaries[i].motion.keyframes = keyframes[i];
    readArray(doc, "probes", probeParamTable(), s.probes, source);
    resolveMeshes(s, doc, source);
    resolveEnvironment(s, source);
    validate(s, source);
    return s;
}

SceneDesc loadScene(const std::string& path, const std::vector<std::string>& overrides) {
    Json doc;
    try {
        doc = Json::parse(readFile(path));
    } catch (const Json::parse_error& e) {
        std::string what = e.what();
        const size_t at = what.find("parse error");
        throw Error(path + ": not valid JSON: " + (at == std::string::npos ? what : what.substr(at)));
    }
    return parseScene(std::move(doc), path, overrides);
}

void checkScene(const SceneDesc& s) {
    parseScene(sceneToJson(s), s.sourcePath.empty() ? "scene '" + s.name + "' (built in code)" : s.sourcePath);
}

Json sceneToJson(const SceneDesc& s) {
    Json out = Json::object();
    out["version"] = s.version;
    Json scalars = writeObject(sceneParamTable(), &s);
    for (auto it = scalars.begin(); it != scalars.end(); ++it) out[it.key()] = it.value();
    if (!s.camera.keyframes.empty()) out["camera"]["keyframes"] = cameraKeyframesToJson(s.camera.keyframes);
    if (!s.views.empty()) {
        Json views = Json::array();
        for (const ViewDesc& v : s.views) {
            SceneDesc tmp;
            tmp.camera = v.camera;
            Json j = Json{{"name", v.name}};
            const Json camera = writeObject(sceneParamTable(), &tmp).at("camera");
            for (auto it = camera.begin(); it != camera.end(); ++it) j[it.key()] = it.value();
            if (!v.camera.keyframes.empty()) j["keyframes"] = cameraKeyframesToJson(v.camera.keyframes);
            views.push_back(j);
        }
        out["views"] = views;
    }
    if (s.domain) {
        FluidBlock tmp;
        tmp.box = *s.domain;
        const Json d = writeObject(fluidBlockParamTable(), &tmp);
        out["domain"] = Json{{"min", d.at("min")}, {"max", d.at("max")}};  // a block's other keys are not a domain's
    }
    auto arrays = [](const ParamTable& t, const auto& items) {
        Json a = Json::array();
        for (const auto& item : items) a.push_back(writeObject(t, &item));
        return a;
    };
    out["fluid_blocks"] = arrays(fluidBlockParamTable(), s.fluidBlocks);
    out["boundaries"] = arrays(boundaryParamTable(), s.boundaries);
    // Only the keys of each entry's kind (a mesh's box comes from the mesh).
    using Keys = std::vector<std::string>;
    for (size_t i = 0; i < s.fluidBlocks.size(); ++i)
        for (const auto& k : s.fluidBlocks[i].mesh.empty() ? Keys{"mesh", "transform"} : Keys{"min", "max"})
            out["fluid_blocks"][i].erase(k);
    for (size_t i = 0; i < s.boundaries.size(); ++i)
        for (const auto& k : s.boundaries[i].type == BoundaryShape::Mesh
                                 ? Keys{"min", "max", "faces"}
                                 : Keys{"mesh", "transform", "sides"})
            out["boundaries"][i].erase(k);
    for (size_t i = 0; i < s.boundaries.size(); ++i) {
        const std::vector<Keyframe>& keys = s.boundaries[i].motion.keyframes;
        if (keys.empty()) continue;
        Json a = Json::array();
        for (const Keyframe& k : keys)
            a.push_back(Json{{"time", k.time},
                             {"position", Json::array({k.position.x, k.position.y, k.position.z})},
                             {"angle", k.angle}});
        out["boundaries"][i]["motion"]["keyframes"] = a;
    }
    out["probes"] = arrays(probeParamTable(), s.probes);
    return out;
}

}  // namespace orilla
