#include "sim/params.h"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <iterator>
#include <optional>
#include <sstream>
#include <type_traits>
#include <utility>

#include "sim/core/error.h"

namespace orilla {

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) {
    throw Error(where + ": " + what);
}

std::string show(const Json& v) {
    std::string s = v.dump();
    return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

double readNumber(const ParamInfo& p, const Json& v, const std::string& where) {
    if (!v.is_number()) fail(where, "expected a number, got " + show(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(where, "expected a finite number");
    const bool low = p.minExclusive ? x <= p.minValue : x < p.minValue;
    if (low || x > p.maxValue) fail(where, "must be in " + p.rangeText() + ", got " + show(v));
    return x;
}

[[noreturn]] void failUnknown(const ParamInfo& p, const std::string& s, const std::string& where) {
    std::string list;
    for (const auto& c : p.choices) list += (list.empty() ? "" : ", ") + c;
    fail(where, "unknown value '" + s + "' (expected one of: " + list + ")");
}

std::string readChoice(const ParamInfo& p, const Json& v, const std::string& where) {
    if (!v.is_string()) fail(where, "expected a string, got " + show(v));
    const std::string s = v.get<std::string>();
    if (!p.choices.empty() && std::find(p.choices.begin(), p.choices.end(), s) == p.choices.end())
        failUnknown(p, s, where);
    return s;
}

// A choice enum by its name (p.choices are the same names, EnumNames<E>, for the message).
template <class E>
E readEnum(const ParamInfo& p, const Json& v, const std::string& where) {
    if (!v.is_string()) fail(where, "expected a string, got " + show(v));
    const std::string s = v.get<std::string>();
    if (const std::optional<E> e = enumFromName<E>(s)) return *e;
    failUnknown(p, s, where);
}

// The name; a value outside the list (only a cast makes one) as its number, which reads back
// as an error naming the key (checkScene), never as some default.
template <class E>
Json enumJson(E e) {
    const char* name = findName(e);
    return name ? Json(name) : Json(static_cast<int>(e));
}

template <class T>
struct OptionalOf {
    using type = void;
};
template <class T>
struct OptionalOf<std::optional<T>> {
    using type = T;
};
// std::optional<E> of a choice enum: unset (a required choice not given yet) is written as null.
template <class T>
constexpr bool kIsOptionalEnum = std::is_enum_v<typename OptionalOf<T>::type>;

Vec3 readVec3(const Json& v, const std::string& where) {
    if (!v.is_array() || v.size() != 3)
        fail(where, "expected an array of 3 numbers, got " + show(v));
    float c[3];
    for (int i = 0; i < 3; ++i) {
        if (!v[i].is_number()) fail(where + "/" + std::to_string(i), "expected a number");
        c[i] = v[i].get<float>();
        if (!std::isfinite(c[i])) fail(where + "/" + std::to_string(i), "expected a finite number");
    }
    return Vec3{c[0], c[1], c[2]};
}

// The double nearest to a float's shortest decimal form, so that params.json shows 0.0125, not
// 0.012500000186264515 (and reads back to the same float).
double decimal(float v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    return std::strtod(std::string(buf, r.ptr).c_str(), nullptr);
}

// Builds entries from accessors returning a reference into the table's object type. Every entry
// has a label and takes the current group.
template <class Obj>
struct Builder {
    ParamTable& table;
    std::string group;
    ParamApply apply = ParamApply::OnReset;  // taken by the entries that follow, like the group

    template <class Access>
    ParamInfo& entry(std::string key, std::string label, ParamKind kind, Access access,
                     std::string help, std::string unit) {
        ParamInfo p;
        p.key = std::move(key);
        p.group = group;
        p.apply = apply;
        p.label = std::move(label);
        p.kind = kind;
        p.help = std::move(help);
        p.unit = std::move(unit);
        p.get = [access](const void* o) -> Json {
            auto& value = access(*const_cast<Obj*>(static_cast<const Obj*>(o)));
            using T = std::decay_t<decltype(value)>;
            if constexpr (std::is_same_v<T, Vec3>)
                return Json::array({decimal(value.x), decimal(value.y), decimal(value.z)});
            else if constexpr (std::is_same_v<T, std::optional<float>>)
                return value ? Json(decimal(*value)) : Json("auto");
            else if constexpr (std::is_same_v<T, float>) return Json(decimal(value));
            else if constexpr (std::is_enum_v<T>) return enumJson(value);
            else if constexpr (kIsOptionalEnum<T>) return value ? enumJson(*value) : Json();
            else return Json(value);
        };
        p.set = [access](const ParamInfo& info, void* o, const Json& v, const std::string& where) {
            auto& value = access(*static_cast<Obj*>(o));
            using T = std::decay_t<decltype(value)>;
            if constexpr (std::is_same_v<T, Vec3>) {
                value = readVec3(v, where);
            } else if constexpr (std::is_same_v<T, bool>) {
                if (!v.is_boolean()) fail(where, "expected true or false, got " + show(v));
                value = v.get<bool>();
            } else if constexpr (std::is_same_v<T, int>) {
                const double x = readNumber(info, v, where);
                if (x != std::floor(x)) fail(where, "expected an integer, got " + show(v));
                value = static_cast<int>(x);
            } else if constexpr (std::is_same_v<T, std::string>) {
                value = readChoice(info, v, where);
            } else if constexpr (std::is_enum_v<T>) {
                value = readEnum<T>(info, v, where);
            } else if constexpr (kIsOptionalEnum<T>) {
                value = readEnum<typename OptionalOf<T>::type>(info, v, where);
            } else if constexpr (std::is_same_v<T, std::optional<float>>) {
                if (v.is_string() && v.get<std::string>() == "auto") value.reset();
                else if (v.is_number()) value = static_cast<float>(readNumber(info, v, where));
                else fail(where, "expected a number or \"auto\", got " + show(v));
            } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
                if (!v.is_array()) fail(where, "expected an array of strings, got " + show(v));
                std::vector<std::string> out;
                for (size_t i = 0; i < v.size(); ++i) {
                    std::string s = readChoice(info, v[i], where + "/" + std::to_string(i));
                    if (std::find(out.begin(), out.end(), s) != out.end())
                        fail(where + "/" + std::to_string(i), "'" + s + "' is listed twice");
                    out.push_back(s);
                }
                value = out;
            } else {
                value = static_cast<T>(readNumber(info, v, where));
            }
        };
        table.entries.push_back(std::move(p));
        return table.entries.back();
    }

    template <class Access>
    ParamInfo& number(std::string key, std::string label, Access a, double lo, double hi,
                      std::string unit, std::string help, bool loExclusive = false) {
        ParamInfo& p = entry(std::move(key), std::move(label), ParamKind::Number, a, std::move(help),
                             std::move(unit));
        p.minValue = lo;
        p.maxValue = hi;
        p.minExclusive = loExclusive;
        return p;
    }
    template <class Access>
    ParamInfo& positive(std::string key, std::string label, Access a, std::string unit, std::string help) {
        return number(std::move(key), std::move(label), a, 0.0, std::numeric_limits<double>::infinity(),
                      std::move(unit), std::move(help), true);
    }
    template <class Access>
    ParamInfo& integer(std::string key, std::string label, Access a, double lo, double hi,
                       std::string help) {
        ParamInfo& p = entry(std::move(key), std::move(label), ParamKind::Integer, a, std::move(help), "");
        p.minValue = lo;
        p.maxValue = hi;
        return p;
    }
    // A choice enum (or a required one, std::optional<E>): the choices are its EnumNames.
    template <class Access>
    ParamInfo& choice(std::string key, std::string label, Access a, std::string help) {
        using T = std::decay_t<decltype(a(std::declval<Obj&>()))>;
        using E = std::conditional_t<std::is_enum_v<T>, T, typename OptionalOf<T>::type>;
        static_assert(std::is_enum_v<E>, "a choice is an enum with EnumNames (scene.h)");
        ParamInfo& p = entry(std::move(key), std::move(label), ParamKind::Choice, a, std::move(help), "");
        for (const EnumName<E>& n : EnumNames<E>::list) p.choices.push_back(n.name);
        return p;
    }
    // A list of distinct strings out of `choices`.
    template <class Access>
    ParamInfo& choiceList(std::string key, std::string label, Access a, std::vector<std::string> choices,
                          std::string help) {
        ParamInfo& p = entry(std::move(key), std::move(label), ParamKind::ChoiceList, a, std::move(help), "");
        p.choices = std::move(choices);
        return p;
    }
    template <class Access>
    ParamInfo& text(std::string key, std::string label, Access a, std::string help) {
        return entry(std::move(key), std::move(label), ParamKind::Text, a, std::move(help), "");
    }
    template <class Access>
    ParamInfo& vec3(std::string key, std::string label, Access a, std::string unit, std::string help) {
        return entry(std::move(key), std::move(label), ParamKind::Vector3, a, std::move(help),
                     std::move(unit));
    }
    // The transform.* keys of a mesh (boundaries and fluid blocks alike).
    template <class Access>
    void meshTransform(Access transform) {
        vec3("transform.scale", "Mesh scale", [transform](Obj& o) -> auto& { return transform(o).scale; },
             "", "mesh scale per axis");
        vec3("transform.rotation", "Mesh rotation",
             [transform](Obj& o) -> auto& { return transform(o).rotation; }, "deg",
             "mesh rotation about x, then y, then z");
        vec3("transform.translation", "Mesh translation",
             [transform](Obj& o) -> auto& { return transform(o).translation; }, "m",
             "mesh translation (applied last)");
    }
    // A number, or a keyword standing for "not set" (an unset std::optional<float>).
    template <class Access>
    ParamInfo& numberOr(std::string key, std::string label, Access access, std::string word, double lo,
                        double hi, std::string unit, std::string help) {
        ParamInfo& p = entry(std::move(key), std::move(label), ParamKind::NumberOrAuto, access,
                             std::move(help), std::move(unit));
        p.minValue = lo;
        p.maxValue = hi;
        p.choices = {word};
        p.get = [access, word](const void* o) -> Json {
            const std::optional<float>& v = access(*const_cast<Obj*>(static_cast<const Obj*>(o)));
            return v ? Json(decimal(*v)) : Json(word);
        };
        p.set = [access, word](const ParamInfo& info, void* o, const Json& v,
                               const std::string& where) {
            std::optional<float>& value = access(*static_cast<Obj*>(o));
            if (v.is_string() && v.get<std::string>() == word) value.reset();
            else if (v.is_number()) value = static_cast<float>(readNumber(info, v, where));
            else fail(where, "expected a number or \"" + word + "\", got " + show(v));
        };
        return p;
    }
    // A point, or "auto" (an unset std::optional<Vec3>). Not on the panel.
    template <class Access>
    ParamInfo& vec3OrAuto(std::string key, std::string label, Access access, std::string unit,
                          std::string help) {
        ParamInfo p;
        p.key = std::move(key);
        p.group = group;
        p.apply = ParamApply::Hidden;
        p.label = std::move(label);
        p.kind = ParamKind::Vector3;
        p.help = std::move(help);
        p.unit = std::move(unit);
        p.choices = {"auto"};
        p.get = [access](const void* o) -> Json {
            const std::optional<Vec3>& v = access(*const_cast<Obj*>(static_cast<const Obj*>(o)));
            if (!v) return Json("auto");
            return Json::array({decimal(v->x), decimal(v->y), decimal(v->z)});
        };
        p.set = [access](const ParamInfo&, void* o, const Json& v, const std::string& where) {
            std::optional<Vec3>& value = access(*static_cast<Obj*>(o));
            if (v.is_string() && v.get<std::string>() == "auto") value.reset();
            else value = readVec3(v, where);
        };
        table.entries.push_back(std::move(p));
        return table.entries.back();
    }
    template <class Access>
    ParamInfo& flag(std::string key, std::string label, Access a, std::string help) {
        return entry(std::move(key), std::move(label), ParamKind::Boolean, a, std::move(help), "");
    }
};

constexpr double kInf = std::numeric_limits<double>::infinity();

#define ACCESS(Type, expr) [](Type & o) -> auto& { return o.expr; }

ParamTable makeSceneTable() {
    ParamTable t;
    // How the panel applies each entry (ParamApply) is decided here, next to the entry: Live
    // where the current particles stay valid under the new value (forces, solver, step, boundary
    // model), OnReset where they do not (the lattice, the mass, the wall samples).
    Builder<SceneDesc> b{t, "Scene"};
    b.apply = ParamApply::Hidden;
    b.text("name", "Name", ACCESS(SceneDesc, name), "scene name (output file names)");
    b.text("description", "Description", ACCESS(SceneDesc, description), "free text");
    b.integer("dimension", "Dimension", ACCESS(SceneDesc, dimension), 2, 3,
              "2 (the x-z plane, y ignored) or 3");

    b.group = "Fluid";
    b.apply = ParamApply::OnReset;
    b.positive("fluid.spacing", "Spacing s", ACCESS(SceneDesc, fluid.spacing), "m",
               "fluid particle spacing s = 2 R_f");
    b.positive("fluid.rest_density", "Rest density ρ0", ACCESS(SceneDesc, fluid.restDensity), "kg/m^3",
               "rho0");
    b.number("fluid.support_factor", "Support factor", ACCESS(SceneDesc, fluid.supportFactor), 1.0, 6.0, "",
             "support radius in particle spacings (cubic spline)");
    b.apply = ParamApply::Live;
    b.vec3("fluid.gravity", "Gravity g", ACCESS(SceneDesc, fluid.gravity), "m/s^2", "gravity");
    b.choice("fluid.viscosity", "Viscosity", ACCESS(SceneDesc, fluid.viscosity),
             "artificial: Monaghan's artificial viscosity; xsph: XSPH velocity smoothing");
    b.number("fluid.viscosity_alpha", "Viscosity α", ACCESS(SceneDesc, fluid.viscosityAlpha), 0, 10, "",
             "Monaghan artificial-viscosity alpha");
    b.number("fluid.xsph_epsilon", "XSPH ε", ACCESS(SceneDesc, fluid.xsphEpsilon), 0, 1, "",
             "XSPH velocity-smoothing factor");
    b.number("fluid.reference_height", "Reference height H", ACCESS(SceneDesc, fluid.referenceHeight), 0,
             kInf, "m", "H for c0 = 10 sqrt(2 g H) and the PCISPH CFL floor; 0 = the fluid column height");

    b.group = "Solver";  // live, like every group down to Damping
    b.choice("solver.type", "Solver", ACCESS(SceneDesc, solver.type), "pressure solver");
    b.number("solver.eta", "Target density error η", ACCESS(SceneDesc, solver.eta), 0, 1, "",
             "PCISPH target on the mean positive density error (fraction of rho0)", true);
    b.integer("solver.min_iterations", "Min iterations", ACCESS(SceneDesc, solver.minIterations), 1, 1000,
              "PCISPH minimum iterations");
    b.integer("solver.max_iterations", "Max iterations", ACCESS(SceneDesc, solver.maxIterations), 1, 1000,
              "PCISPH maximum iterations");
    b.number("solver.relaxation", "Relaxation", ACCESS(SceneDesc, solver.relaxation), 0, 1, "",
             "PCISPH: fraction of the delta correction applied per iteration", true);
    b.number("solver.sound_speed", "Sound speed c0", ACCESS(SceneDesc, solver.soundSpeed), 0, kInf, "m/s",
             "c0; 0 = 10 sqrt(2 g H)");
    b.number("solver.gamma", "Tait exponent γ", ACCESS(SceneDesc, solver.gamma), 1, 10, "",
             "Tait EOS exponent");
    b.flag("solver.clamp_negative_pressure", "Clamp p ≥ 0", ACCESS(SceneDesc, solver.clampNegativePressure),
           "clamp p >= 0 (no tensile forces at the free surface)");

    b.group = "Neighbour search";
    b.choice("search.cell_size", "Cell size", ACCESS(SceneDesc, search.cellSize),
             "the fluid grid's cell edge: the support radius (27-cell walk), half of it (125-cell "
             "walk) or twice it (8-cell block); auto: half (the fastest on the CPU and the H100); "
             "the boundary samples have their own (search.boundary_cell_size)");
    b.choice("search.boundary_cell_size", "Boundary cell size", ACCESS(SceneDesc, search.boundaryCellSize),
             "grid cell edge of the boundary samples' own grid (the same choices); auto: the "
             "support radius (an eighth of the half-support cells' memory for the samples' cell "
             "ranges, and the faster wall kernels on an H100); another size walks the samples in "
             "another order, the same terms to rounding");
    b.flag("search.prune", "Pruned walk", ACCESS(SceneDesc, search.prune),
           "skip the grid cells beyond the support radius (pruned walk)");
    b.choice("search.neighbour_list", "Neighbour list", ACCESS(SceneDesc, search.neighbourList),
             "the density pass records each particle's neighbours (and the ghost models' wall "
             "particles their ghosts) and the step's later passes read them instead of walking the "
             "grid (the same sums, bit for bit); auto: on while the list takes at most 2 GiB on the "
             "CPU, a quarter of the card's free memory on CUDA");
    b.choice("search.wall_selection", "Wall selection", ACCESS(SceneDesc, search.wallSelection),
             "the boundary model's kernels run over the particles that have a wall term only (the "
             "same state, bit for bit); auto: on the CPU always; on CUDA when there are more particles "
             "than the card holds threads at once, or for the ghost models (Oger 2006, "
             "Perea-Cordero's ghost readings) with the neighbour list, whose ghost list needs it");
    b.integer("search.wall_lanes", "Wall lanes", ACCESS(SceneDesc, search.wallLanes), 0, 32,
              "the lanes sharing a particle's walk over the ghosts or the boundary samples in the "
              "boundary models' wall kernels: a power of two, threads of a warp on CUDA; the CPU adds "
              "the terms in the same order, so the sums are the same on both backends (they change "
              "with the value); 0 = auto: up to 2M fluid particles 4, or 2 for the ghost models "
              "(Oger, Perea-Cordero's ghost readings), 1 beyond");
    b.number("search.list_headroom", "List headroom", ACCESS(SceneDesc, search.listHeadroom), 1, 4, "",
             "neighbour-list slots per particle over the lattice points within the support (a "
             "particle with more neighbours walks the grid)");
    b.choice("search.list_gradients", "List gradients", ACCESS(SceneDesc, search.listGradients),
             "the neighbour list also stores each pair's kernel-gradient factor (4 B a slot); off: "
             "the passes compute it from the pair's distance (the same float, bit for bit) and the "
             "list takes half the memory; auto: on the CPU, and on CUDA while the list has at most 48 "
             "slots a particle (support 2 spacings: 36; 2.4: 75)");
    b.choice("search.list_predicted_density", "List predicted density",
             ACCESS(SceneDesc, search.listPredictedDensity),
             "PCISPH: the predicted density sums over the neighbour list's pairs (those within the "
             "support at the step's evaluation positions) instead of walking the grid, as "
             "SPlisHSPlasH does; a pair that enters the support within the step is dropped; auto: "
             "in the steps whose fastest particle moves at most half a smoothing length (every "
             "step of a CFL-limited run at time.cfl <= 0.5)");

    b.group = "Integrator";
    b.choice("integrator.type", "Integrator", ACCESS(SceneDesc, integrator.type), "time integrator");
    b.positive("integrator.beta0", "β0", ACCESS(SceneDesc, integrator.beta0), "", "Modak-Sotelino beta0");
    b.number("integrator.beta1", "β1", ACCESS(SceneDesc, integrator.beta1), 0, 2, "",
             "Modak-Sotelino beta1 (velocity weight)");
    b.number("integrator.beta2", "β2", ACCESS(SceneDesc, integrator.beta2), 0, 4, "",
             "Modak-Sotelino beta2 (displacement weight)");

    b.group = "Time step";
    b.choice("time.step", "Step", ACCESS(SceneDesc, time.step), "fixed: dt; cfl: the CFL limit, at most dt");
    b.positive("time.dt", "dt", ACCESS(SceneDesc, time.dt), "s", "the fixed step, or the largest step");
    b.number("time.cfl", "CFL factor", ACCESS(SceneDesc, time.cfl), 0, 2, "", "CFL factor", true);
    b.positive("time.duration", "Duration", ACCESS(SceneDesc, time.duration), "s", "simulated time").apply =
        ParamApply::Hidden;  // an interactive session runs until it is closed
    b.choice("time.rejection", "Step rejection", ACCESS(SceneDesc, time.rejection),
             "redo a failing step at half the step (auto: on for cfl steps, off for fixed)");
    b.integer("time.max_rejections", "Max rejections", ACCESS(SceneDesc, time.maxRejections), 0, 20,
              "halvings allowed per step (the smallest step is dt / 2^N)");
    b.positive("time.cfl_max", "Max CFL number", ACCESS(SceneDesc, time.cflMax), "",
               "rejection guard: max |v| dt / h_M at the end of the step");
    b.positive("time.max_density_error", "Max density error", ACCESS(SceneDesc, time.maxDensityError), "",
               "rejection guard: max rho / rho0 - 1 of the pressure solve");
    b.number("time.unconverged_tolerance", "Unconverged tolerance", ACCESS(SceneDesc, time.unconvergedTolerance),
             1, kInf, "", "rejection guard: a PCISPH solve that ends at its iteration cap fails only if "
             "its mean density error is above this many times eta (1: any unconverged solve)");
    b.number("time.growth", "Step growth", ACCESS(SceneDesc, time.growth), 1, 10, "",
             "step growth per accepted step after a rejection");
    b.number("time.hydrostatic_compression", "Hydrostatic compression",
             ACCESS(SceneDesc, time.hydrostaticCompression), 0, kInf, "",
             "PCISPH step bound: the compression (x eta) the deepest particle of a column "
             "of the reference height may need to be held at the minimum iterations (0 = no bound)");

    b.group = "Damping";
    b.number("damping.until", "Until", ACCESS(SceneDesc, damping.until), 0, kInf, "s",
             "damped settling phase ends at this time (0 = none)");
    b.positive("damping.time_scale", "Time scale", ACCESS(SceneDesc, damping.timeScale), "s",
               "velocity decay time of the settling phase");

    b.group = "Boundary";  // on reset: each method fills the tank to its own wall clearance
    b.apply = ParamApply::OnReset;
    b.choice("boundary.method", "Method", ACCESS(SceneDesc, boundary.method),
             "boundary model: Akinci 2012 samples, the Perea-Cordero contour particles, Oger 2006 "
             "ghost particles, Becker 2009 direct forcing");
    b.choice("boundary.reading", "Reading", ACCESS(SceneDesc, boundary.reading),
             "reading of the method's paper: default (the stable reading of "
             "docs/method.md) or paper_literal (perea_cordero: the switches as printed)");
    b.positive("boundary.spacing", "Sample spacing", ACCESS(SceneDesc, boundary.spacing), "R_f",
               "boundary sample spacing in units of R_f (printed: 1.9)");
    b.positive("boundary.radius_factor", "Sample radius R_c", ACCESS(SceneDesc, boundary.radiusFactor), "R_f",
               "boundary particle radius R_c in units of R_f");
    {
        ParamInfo& p = b.entry("boundary.sample_offset", "Sample offset", ParamKind::NumberOrAuto,
                               ACCESS(SceneDesc, boundary.sampleOffset),
                               "samples lie this far behind the surface; auto = the method's",
                               "R_f");
        p.minValue = -10;
        p.maxValue = 10;
    }

    b.group = "Boundary: Akinci 2012";  // the methods' switches: live
    b.apply = ParamApply::Live;
    b.number("boundary.akinci2012.viscosity", "Friction σ", ACCESS(SceneDesc, boundary.akinci2012.viscosity),
             0, 10, "", "Akinci boundary friction sigma (0 = free slip)");
    b.choice("boundary.akinci2012.pressure", "Pressure term", ACCESS(SceneDesc, boundary.akinci2012.pressure),
             "single: p_i/rho_i^2 as Akinci et al. 2012 print it; mirrored: p_k = p_i in the symmetric "
             "term (2 p_i/rho_i^2)");

    b.group = "Boundary: Oger 2006";
    b.choice("boundary.oger2006.slip", "Ghost velocity", ACCESS(SceneDesc, boundary.oger2006.slip),
             "ghost velocity: the normal part mirrored (free slip) or 2 U_w - u_j (no slip)");
    b.number("boundary.oger2006.alpha", "Ghost viscosity α", ACCESS(SceneDesc, boundary.oger2006.alpha), 0,
             10, "", "Monaghan artificial-viscosity alpha of the fluid-ghost pairs");
    b.flag("boundary.oger2006.hydrostatic", "Hydrostatic ghost pressure",
           ACCESS(SceneDesc, boundary.oger2006.hydrostatic),
           "ghost pressure p_j + rho0 g.(x_G - x_j) (off: p_j)");
    b.choice("boundary.oger2006.planes", "Mirror planes", ACCESS(SceneDesc, boundary.oger2006.planes),
             "mirror planes: the exact geometry's, or least-squares fits to the boundary samples per "
             "surface");

    b.group = "Boundary: Becker 2009";
    b.choice("boundary.becker2009.density", "Near-wall density",
             ACCESS(SceneDesc, boundary.becker2009.density),
             "near-wall density: the fluid sum over the kernel's fluid fraction, or the published "
             "Shepard form sum m W / sum (m / rho_j) W");
    b.number("boundary.becker2009.restitution", "Restitution ε",
             ACCESS(SceneDesc, boundary.becker2009.restitution), 0, 1, "",
             "coefficient of restitution eps (0: inelastic)");
    b.number("boundary.becker2009.slip", "Slip c_slip", ACCESS(SceneDesc, boundary.becker2009.slip), 0, 1, "",
             "coefficient of slip: the tangential velocity kept at contact (1: free slip)");
    b.integer("boundary.becker2009.max_iterations", "Detection passes",
              ACCESS(SceneDesc, boundary.becker2009.maxIterations), 1, 10,
              "detection passes of the direct forcing's predictor-corrector");
    b.flag("boundary.becker2009.solver_contact", "Solver contact",
           ACCESS(SceneDesc, boundary.becker2009.solverContact),
           "the PCISPH prediction holds particles at the contact distance");
    b.choice("boundary.becker2009.planes", "Contact planes", ACCESS(SceneDesc, boundary.becker2009.planes),
             "contact planes: the exact geometry's, or least-squares fits to the boundary samples per "
             "surface");

    // Perea-Cordero switches (docs/scene-format.md, "boundary.perea_cordero"; docs/method.md).
    b.group = "Boundary: Perea-Cordero";
#define PC(field) ACCESS(SceneDesc, boundary.pereaCordero.field)
    b.choice("boundary.perea_cordero.interaction_test", "Interaction test", PC(interactionTest),
             "eq. 1: approach and contact within the step, or theta >= theta_min within h (printed)");
    b.number("boundary.perea_cordero.theta_contact", "θ_contact", PC(thetaContact), -1, 1, "",
             "cos of the widest approach angle of the contact test (0 = any approach)");
    b.number("boundary.perea_cordero.theta_min", "θ_min", PC(thetaMin), -1, 1, "",
             "cos theta_min of eq. 1 (theta_only, K'_i, corner passes)");
    b.number("boundary.perea_cordero.delta", "δ", PC(delta), 0, 1, "R_f",
             "contact thickness; lambda = R_f + R_c + delta");
    b.number("boundary.perea_cordero.contact_band", "Contact band", PC(contactBand), 0, 2, "R_f",
             "contact layer beyond lambda whose particles get the wall's tangential condition "
             "(beta) without reaching contact: the wall force holds the first layer just off it");
    b.choice("boundary.perea_cordero.slip_form", "Slip form", PC(slipForm),
             "eqs. 2-9: one normal from the boundary neighbours, per-sample projections (eq. 8), "
             "or eq. 8 with its printed prefactor");
    b.choice("boundary.perea_cordero.slip_set", "Slip set", PC(slipSet),
             "samples of the slip term: all within h, or K'_i");
    b.choice("boundary.perea_cordero.velocity_estimate", "Velocity estimate", PC(velocityEstimate),
             "velocity the restriction acts on: v*, its Shepard average, or printed eq. 6");
    b.numberOr("boundary.perea_cordero.alpha", "α", PC(alpha), "robin", 0, 1e6, "",
               "normal factor: robin (eqs. 10-15 from each boundary's bc) or a constant");
    b.number("boundary.perea_cordero.alpha_max", "α_max", PC(alphaMax), 0, 1e6, "", "clamp of alpha");
    b.numberOr("boundary.perea_cordero.beta", "β", PC(beta), "per_boundary", 0, 1, "",
               "tangential factor for every boundary, or each boundary's beta");
    b.choice("boundary.perea_cordero.position_form", "Position form", PC(positionForm),
             "restricted position: projection to lambda, eqs. 16-17, or none");
    b.choice("boundary.perea_cordero.contact_surface", "Contact surface", PC(contactSurface),
             "contact projection: onto the contact distance from the exact surface (flat, as the "
             "wall force assumes), or to lambda from every sample (the spheres' egg-crate envelope, "
             "printed)");
    b.flag("boundary.perea_cordero.eq20_dt", "Eq. 20 with 1/dt", PC(eq20Dt),
           "eq. 20 with the 1/dt it drops as printed");
    b.choice("boundary.perea_cordero.eq20_form", "Eq. 20 form", PC(eq20Form),
             "eq. 20 matches |dv| (printed: magnitude) or the part of dv along sum grad W, the only "
             "direction a pressure at i can push");
    b.choice("boundary.perea_cordero.pressure_restriction", "P′ consumer", PC(pressureRestriction),
             "consumer of P' (eq. 20): output only, neighbours' forces, added to p, replaces p");
    b.choice("boundary.perea_cordero.collision_radius", "Collision radius", PC(collisionRadius),
             "Algorithm 3 hit distance: R_c + delta, or lambda");
    b.choice("boundary.perea_cordero.density_restriction", "ρ′ consumer", PC(densityRestriction),
             "consumer of rho' (eq. 22): output field, next step's first PCISPH density, none");
    b.flag("boundary.perea_cordero.collision_pass", "Collision pass", PC(collisionPass),
           "Algorithm 3 segment test");
    b.integer("boundary.perea_cordero.corner_passes", "Corner passes", PC(cornerPasses), 1, 3,
              "normal removals per step (passes 2-3 handle corners)");
    b.choice("boundary.perea_cordero.wall_density", "Wall density", PC(wallDensity),
             "near-wall density: the wall's share of the kernel as rho0 (1 - gamma) from the exact "
             "geometry, the fluid sum over gamma, the samples' volumes, the fluid mirrored across "
             "the wall planes, or none (the paper)");
    b.flag("boundary.perea_cordero.solver_contact", "Solver contact", PC(solverContact),
           "the PCISPH prediction keeps particles at contact distance from the walls");
    b.choice("boundary.perea_cordero.wall_force", "Wall force", PC(wallForce),
             "pressure force of the wall's share of the kernel: none (the wall acts through the "
             "restriction only), a virtual fluid at p_i, or at its hydrostatic continuation, or the "
             "fluid mirrored across the wall planes with hydrostatic ghost pressures");
    b.number("boundary.perea_cordero.wall_force_ramp", "Wall force ramp", PC(wallForceRamp), 0, 4, "dp",
             "distance beyond contact over which the wall force fades in (0: full force at "
             "contact); the restriction alone holds the first layer at contact");
#undef PC

    b.group = "Camera";
    b.apply = ParamApply::View;
    b.vec3("camera.target", "Target", ACCESS(SceneDesc, camera.target), "m", "orbit centre");
    b.positive("camera.distance", "Distance", ACCESS(SceneDesc, camera.distance), "m", "orbit radius");
    b.number("camera.azimuth", "Azimuth", ACCESS(SceneDesc, camera.azimuth), -360, 360, "deg", "azimuth");
    b.number("camera.elevation", "Elevation", ACCESS(SceneDesc, camera.elevation), -90, 90, "deg",
             "elevation");
    b.number("camera.fov", "Field of view", ACCESS(SceneDesc, camera.fov), 1, 170, "deg",
             "vertical field of view");
    b.number("camera.orbit_speed", "Orbit speed", ACCESS(SceneDesc, camera.orbitSpeed), -360, 360, "deg/s",
             "orilla render: orbit_speed x t (simulated time) added to the azimuth, on top of "
             "camera.keyframes (the interactive view keeps the static camera)");

    // The look of a frame (docs/rendering.md, "Boundaries"): the view only.
    b.group = "Look";
    b.apply = ParamApply::View;
    b.choice("render.boundaries", "Boundaries", ACCESS(SceneDesc, render.boundaries),
             "how boundaries are drawn: triangles (walls; auto), samples (the boundary particles, "
             "a method picture), glass (transparent walls over the fluid), hidden");
    b.vec3("render.wall_color", "Wall colour", ACCESS(SceneDesc, render.wallColor), "",
           "RGB in [0, 1] of walls without a colour of their own (boundaries[i].color, a mesh material)");
    b.number("render.glass_opacity", "Glass opacity", ACCESS(SceneDesc, render.glassOpacity), 0, 1, "",
             "opacity of a glass wall seen face on (more at grazing angles)");
    b.vec3("render.background", "Background", ACCESS(SceneDesc, render.background), "", "RGB in [0, 1]");
    b.vec3OrAuto("render.light_direction", "Key light", ACCESS(SceneDesc, render.lightDirection), "",
                 "world direction towards the key light; auto: from the upper left behind the camera");
    b.vec3("render.water_color", "Water colour", ACCESS(SceneDesc, render.waterColor), "",
           "surface mode: RGB in [0, 1] that thick water scatters");
    b.vec3("render.absorption", "Absorption", ACCESS(SceneDesc, render.absorption), "1/m",
           "surface mode: Beer-Lambert absorption per RGB channel (the scene behind, through the thickness)");
    b.number("render.spray", "Spray", ACCESS(SceneDesc, render.spray), 0, 1, "",
             "surface mode: a particle whose density is below this fraction of the rest density (a "
             "droplet, the thinnest sheets) is drawn as white spray outside the surface; 0 = none");
    b.text("render.environment", "Environment map", ACCESS(SceneDesc, render.environment),
           "surface mode: an equirectangular image (PNG, JPEG, ...; its top row the zenith, its left "
           "edge the -x direction, azimuth counter-clockwise about z) that the water reflects, "
           "relative to the scene file; empty: a sky gradient over the background");
    b.flag("render.surface_field", "Surface field", ACCESS(SceneDesc, render.surfaceField),
           "surface mode: tint the water by the colour field (output.color), with its colour bar");
    b.flag("render.point_sprites", "Point sprites", ACCESS(SceneDesc, render.pointSprites),
           "draw the particles as point sprites (one vertex each) where the camera keeps away from the "
           "domain; false: instanced quads (the same pixels)");
    b.flag("render.compute_splats", "Compute splats", ACCESS(SceneDesc, render.computeSplats),
           "where the fluid's point sprites (and the shadow map's casters) are small, at most 24 "
           "pixels a side, rasterise them in a compute shader instead of the GL's rasteriser (the "
           "same pixels; faster on GPUs with few graphics units, such as the H100)");

    b.group = "Output";
    b.apply = ParamApply::Hidden;
    b.flag("output.acceleration", "Keep acceleration", ACCESS(SceneDesc, output.acceleration),
           "keep the last step's acceleration (16 bytes a particle) for the snapshots and the exports' "
           "acceleration field; off leaves it out of both (Modak-Sotelino keeps it: its predictor reads it)");
    b.number("output.snapshot_every", "Snapshot interval", ACCESS(SceneDesc, output.snapshotEvery), 0, kInf,
             "s", "snapshot interval of simulated time (0 = only at the end)");
    b.choice("output.snapshot_precision", "Snapshot precision", ACCESS(SceneDesc, output.snapshotPrecision),
             "the periodic snapshots: the full state (bit-exact, --resume continues from it), or for "
             "rendering only positions, velocities, density and pressure as float32 (compact) or "
             "half floats (half, positions within 5e-4 spacing); step 0, the end and a stop are full");
    b.number("output.surface_cell", "Surface cell", ACCESS(SceneDesc, output.surfaceCell), 0.05, 4,
             "spacings", "--export surface.*: the marching grid's cell");
    b.number("output.surface_support", "Surface support", ACCESS(SceneDesc, output.surfaceSupport), 1, 8,
             "spacings", "--export surface.*: the colour field kernel's support radius");
    b.number("output.surface_iso", "Surface iso level", ACCESS(SceneDesc, output.surfaceIso), 0.01, 0.99, "",
             "--export surface.*: the level of the normalised colour field (1 inside at rest density)");
    b.number("output.probe_interval", "Probe interval", ACCESS(SceneDesc, output.probeInterval), 0, kInf, "s",
             "probe sampling interval (0 = every step)");
    b.number("output.profile_interval", "Profile interval", ACCESS(SceneDesc, output.profileInterval), 0,
             kInf, "s", "interval of the near-wall profile rows of profiles.csv (0 = every step)");
    b.integer("output.fps", "Frame rate", ACCESS(SceneDesc, output.fps), 1, 1000,
              "rendered frames per second");
    b.integer("output.width", "Width", ACCESS(SceneDesc, output.width), 16, 16384, "frame width [px]");
    b.integer("output.height", "Height", ACCESS(SceneDesc, output.height), 16, 16384, "frame height [px]");
    b.choice("output.color", "Colour field", ACCESS(SceneDesc, output.color), "colour field").apply =
        ParamApply::View;

    b.group = "Limits";
    b.apply = ParamApply::Live;
    b.number("limits.max_lost_fraction", "Max lost fraction", ACCESS(SceneDesc, limits.maxLostFraction), 0, 1,
             "", "fraction of particles outside the domain that counts as divergence");
    b.positive("limits.max_speed_factor", "Max speed / c0", ACCESS(SceneDesc, limits.maxSpeedFactor), "",
               "a particle faster than this times c0 counts as divergence");
    return t;
}

ParamTable makeFluidBlockTable() {
    ParamTable t;
    Builder<FluidBlock> b{t, "Fluid blocks"};
    b.vec3("min", "Min corner", ACCESS(FluidBlock, box.min), "m", "lower corner");
    b.vec3("max", "Max corner", ACCESS(FluidBlock, box.max), "m", "upper corner");
    b.vec3("velocity", "Initial velocity", ACCESS(FluidBlock, velocity), "m/s", "initial velocity");
    // --- mesh fluid blocks (docs/meshes.md) ---
    b.text("mesh", "Mesh file", ACCESS(FluidBlock, mesh),
           "fill this closed mesh instead of min/max (relative to the scene file)");
    b.meshTransform(ACCESS(FluidBlock, transform));
    return t;
}

ParamTable makeBoundaryTable() {
    ParamTable t;
    Builder<BoundaryDesc> b{t, "Boundaries"};
    b.text("name", "Name", ACCESS(BoundaryDesc, name), "label");
    b.choice("type", "Geometry", ACCESS(BoundaryDesc, type),
             "geometry: box (min, max, faces) or mesh (mesh, transform, sides)");
    b.vec3("min", "Min corner", ACCESS(BoundaryDesc, box.min), "m", "lower corner");
    b.vec3("max", "Max corner", ACCESS(BoundaryDesc, box.max), "m", "upper corner");
    b.choice("orientation", "Orientation", ACCESS(BoundaryDesc, orientation),
             "inside: a container (fluid within); outside: an obstacle");
    b.choiceList("faces", "Faces", ACCESS(BoundaryDesc, faces),
                 std::vector<std::string>(std::begin(kFaceNames), std::end(kFaceNames)),
                 "the faces that are walls (e.g. leave out +z for an open top)");
    b.choice("bc.type", "Condition", ACCESS(BoundaryDesc, bc.type),
             "normal-velocity condition (methods that use one)");
    b.number("bc.gamma", "Robin γ", ACCESS(BoundaryDesc, bc.gamma), 0, kInf, "m", "Robin gamma");
    b.number("bc.sigma", "Robin σ", ACCESS(BoundaryDesc, bc.sigma), 0, kInf, "", "Robin sigma");
    b.number("bc.value", "Condition value", ACCESS(BoundaryDesc, bc.value), -kInf, kInf, "m/s",
             "boundary value");
    b.number("beta", "Tangential factor β", ACCESS(BoundaryDesc, beta), 0, 1, "",
             "tangential factor: 1 free slip, 0 no slip");
    b.vec3("velocity", "Wall velocity", ACCESS(BoundaryDesc, velocity), "m/s",
           "rigid surface velocity (motion constant; a dynamic body's initial velocity)");
    // --- motion and rigid bodies (docs/bodies.md) ---
    b.choice("motion.type", "Motion", ACCESS(BoundaryDesc, motion.type),
             "constant: velocity and angular_velocity; sinusoidal; keyframes");
    b.vec3("motion.angular_velocity", "Angular velocity", ACCESS(BoundaryDesc, motion.angularVelocity),
           "rad/s", "constant: the rotation vector about the pivot (a dynamic body's initial one)");
    b.vec3OrAuto("motion.pivot", "Pivot", ACCESS(BoundaryDesc, motion.pivot), "m",
                 "the point the boundary turns about; auto: the centre of the box or mesh bounds");
    b.number("motion.amplitude", "Amplitude", ACCESS(BoundaryDesc, motion.amplitude), -kInf, kInf, "m",
             "sinusoidal: translation amplitude along motion.axis");
    b.vec3("motion.axis", "Translation axis", ACCESS(BoundaryDesc, motion.axis), "",
           "sinusoidal: the direction of the translation (normalised)");
    b.number("motion.frequency", "Frequency", ACCESS(BoundaryDesc, motion.frequency), 0, kInf, "Hz",
             "sinusoidal: f of sin(2 pi f t + phase)");
    b.number("motion.phase", "Phase", ACCESS(BoundaryDesc, motion.phase), -kInf, kInf, "rad",
             "sinusoidal: the phase of sin(2 pi f t + phase)");
    b.number("motion.angle_amplitude", "Angle amplitude", ACCESS(BoundaryDesc, motion.angleAmplitude),
             -kInf, kInf, "deg", "sinusoidal: rotation amplitude about motion.rotation_axis");
    b.vec3("motion.rotation_axis", "Rotation axis", ACCESS(BoundaryDesc, motion.rotationAxis), "",
           "sinusoidal, keyframes: the axis of the angle, through the pivot (normalised)");
    b.flag("dynamic", "Dynamic body", ACCESS(BoundaryDesc, dynamic),
           "a rigid body pushed by the fluid (an obstacle box or closed mesh; density or mass)");
    b.numberOr("density", "Body density", ACCESS(BoundaryDesc, density), "auto", 0, kInf, "kg/m^3",
               "dynamic: the body's density (or give mass)");
    b.numberOr("mass", "Body mass", ACCESS(BoundaryDesc, mass), "auto", 0, kInf, "kg",
               "dynamic: the body's mass (2-D: per unit depth; or give density)");
    b.choiceList("fixed", "Locked axes", ACCESS(BoundaryDesc, fixed),
                 std::vector<std::string>(std::begin(kBodyAxisNames), std::end(kBodyAxisNames)),
                 "dynamic: locked translations (x, y, z) and rotations (rx, ry, rz), world axes");
    b.number("restitution", "Contact restitution", ACCESS(BoundaryDesc, restitution), 0, 1, "",
             "dynamic: restitution of the body's contact with the other boundaries");
    // --- mesh boundaries (docs/meshes.md) ---
    b.text("mesh", "Mesh file", ACCESS(BoundaryDesc, mesh),
           "type mesh: any file assimp reads (relative to the scene file)");
    b.meshTransform(ACCESS(BoundaryDesc, transform));
    b.choice("sides", "Sides", ACCESS(BoundaryDesc, sides),
             "two: an open sheet, sampled with offset 0, penetration = crossing it; auto: two "
             "for an open mesh, one for a closed one");
    // --- drawing (docs/rendering.md) ---
    b.choice("draw", "Drawn as", ACCESS(BoundaryDesc, draw),
             "rendering: triangles, samples, glass or hidden; auto: render.boundaries");
    b.vec3OrAuto("color", "Colour", ACCESS(BoundaryDesc, color), "",
                 "rendering: RGB in [0, 1]; auto: the mesh's material colour, else render.wall_color");
    return t;
}

ParamTable makeProbeTable() {
    ParamTable t;
    Builder<ProbeDesc> b{t, "Probes"};
    b.text("name", "Name", ACCESS(ProbeDesc, name), "file name under probes/");
    b.choice("type", "Type", ACCESS(ProbeDesc, type), "probe kind");
    b.vec3("position", "Position", ACCESS(ProbeDesc, position), "m",
           "pressure: the point; height: x, y of the gauge line");
    b.number("origin", "Origin", ACCESS(ProbeDesc, origin), -kInf, kInf, "m",
             "surge_front: x of the back wall");
    b.number("floor", "Floor", ACCESS(ProbeDesc, floor), -kInf, kInf, "m", "surge_front: z of the floor");
    b.vec3("normal", "Wall normal", ACCESS(ProbeDesc, normal), "",
           "wall_pressure, wall_force, wall_profile: the wall normal into the fluid ([0,0,0] = from the surface)");
    b.number("half_width", "Half-width", ACCESS(ProbeDesc, halfWidth), 0, kInf, "m",
             "wall_force, wall_profile: lateral half-width of the wall patch");
    b.number("depth", "Depth", ACCESS(ProbeDesc, depth), 0, kInf, "m",
             "wall_profile: distance from the wall covered (0 = 8 spacings)");
    return t;
}

#undef ACCESS

size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<size_t> d(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) d[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t prev = d[0];
        d[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            size_t cur = d[j];
            d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (a[i - 1] != b[j - 1])});
            prev = cur;
        }
    }
    return d[b.size()];
}

std::string leafOf(const std::string& key) {
    size_t dot = key.rfind('.');
    return dot == std::string::npos ? key : key.substr(dot + 1);
}

}  // namespace

std::string ParamInfo::rangeText() const {
    std::ostringstream s;
    s << (minExclusive ? "(" : "[");
    if (std::isinf(minValue)) s << "-inf"; else s << minValue;
    s << ", ";
    if (std::isinf(maxValue)) s << "inf"; else s << maxValue;
    s << "]";
    return s.str();
}

const ParamInfo* ParamTable::find(const std::string& key) const {
    for (const auto& e : entries)
        if (e.key == key) return &e;
    return nullptr;
}

bool ParamTable::hasPrefix(const std::string& prefix) const {
    const std::string p = prefix + ".";
    for (const auto& e : entries)
        if (e.key.compare(0, p.size(), p) == 0) return true;
    return false;
}

std::string ParamTable::closest(const std::string& key) const {
    std::string best;
    size_t bestD = 3;  // suggest only near misses
    for (const auto& e : entries) {
        size_t d = std::min(editDistance(key, e.key), editDistance(leafOf(key), leafOf(e.key)));
        if (d < bestD) {
            bestD = d;
            best = e.key;
        }
    }
    return best;
}

const ParamTable& sceneParamTable() {
    static const ParamTable t = makeSceneTable();
    return t;
}
const ParamTable& fluidBlockParamTable() {
    static const ParamTable t = makeFluidBlockTable();
    return t;
}
const ParamTable& boundaryParamTable() {
    static const ParamTable t = makeBoundaryTable();
    return t;
}
const ParamTable& probeParamTable() {
    static const ParamTable t = makeProbeTable();
    return t;
}

namespace {
void readObjectAt(const Json& object, const ParamTable& table, void* target,
                  const std::string& source, const std::string& pointer,
                  const std::string& prefix) {
    if (!object.is_object())
        fail(source + ": " + (pointer.empty() ? "/" : pointer), "expected an object");
    for (auto it = object.begin(); it != object.end(); ++it) {
        const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
        const std::string where = pointer + "/" + it.key();
        if (const ParamInfo* p = table.find(key)) {
            p->assign(target, it.value(), source + ": " + where);
        } else if (table.hasPrefix(key)) {
            readObjectAt(it.value(), table, target, source, where, key);
        } else {
            std::string hint = table.closest(key);
            fail(source + ": " + where,
                 "unknown key '" + it.key() + "'" +
                     (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
        }
    }
}
}  // namespace

void readObject(const Json& object, const ParamTable& table, void* target,
                const std::string& source, const std::string& pointer) {
    readObjectAt(object, table, target, source, pointer, "");
}

Json writeObject(const ParamTable& table, const void* target) {
    Json out = Json::object();
    for (const auto& e : table.entries) {
        Json* node = &out;
        std::string key = e.key;
        size_t dot;
        while ((dot = key.find('.')) != std::string::npos) {
            node = &(*node)[key.substr(0, dot)];
            key = key.substr(dot + 1);
        }
        (*node)[key] = e.get(target);
    }
    return out;
}

}  // namespace orilla
