#include "app/validate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>
#include <sstream>

#include "app/build_info.h"
#include "app/cli.h"
#include "app/interrupt.h"
#include "app/methods.h"
#include "app/runner.h"
#include "app/table.h"
#include "app/text.h"
#include "render/image.h"
#include "render/plot.h"
#include "sim/core/backend.h"
#include "sim/core/error.h"
#include "sim/core/file_io.h"
#include "sim/params.h"
#include "sim/scene_loader.h"

#ifndef ORILLA_SOURCE_DIR
#define ORILLA_SOURCE_DIR "."
#endif

namespace fs = std::filesystem;

namespace orilla::app {

std::vector<std::string> defaultValidateMethods() {
    return {"perea_cordero", "oger2006", "becker2009", "akinci2012"};
}

namespace {

// [SECTION] reading a case file ------------------------------------------------------------------

struct Reader {
    std::string file;
    [[noreturn]] void fail(const std::string& ptr, const std::string& what) const {
        throw Error(file + ": " + ptr + ": " + what);
    }
    const Json& need(const Json& o, const std::string& key, const std::string& ptr) const {
        if (!o.is_object() || !o.contains(key)) fail(ptr + "/" + key, "missing");
        return o.at(key);
    }
    std::string text(const Json& o, const std::string& key, const std::string& ptr,
                     const std::string* fallback = nullptr) const {
        if (!o.contains(key)) {
            if (fallback) return *fallback;
            fail(ptr + "/" + key, "missing");
        }
        if (!o.at(key).is_string()) fail(ptr + "/" + key, "expected a string");
        return o.at(key).get<std::string>();
    }
    std::string text(const Json& o, const std::string& key, const std::string& ptr, const char* fallback) const {
        const std::string f = fallback;
        return text(o, key, ptr, &f);
    }
    double number(const Json& o, const std::string& key, const std::string& ptr,
                  const double* fallback = nullptr) const {
        if (!o.contains(key)) {
            if (fallback) return *fallback;
            fail(ptr + "/" + key, "missing");
        }
        if (!o.at(key).is_number()) fail(ptr + "/" + key, "expected a number");
        const double v = o.at(key).get<double>();
        if (!std::isfinite(v)) fail(ptr + "/" + key, "not finite");
        return v;
    }
    double number(const Json& o, const std::string& key, const std::string& ptr, double fallback) const {
        return number(o, key, ptr, &fallback);
    }
    void known(const Json& o, const std::string& ptr, std::initializer_list<const char*> keys) const {
        if (!o.is_object()) fail(ptr.empty() ? "/" : ptr, "expected an object");
        for (auto it = o.begin(); it != o.end(); ++it) {
            bool ok = false;
            std::string list;
            for (const char* k : keys) ok |= it.key() == k, list += (list.empty() ? "" : ", ") + std::string(k);
            if (!ok) fail(ptr + "/" + it.key(), "unknown key (known: " + list + ")");
        }
    }
    // Two numbers [A, B] at `key` (A < B where `increasing`); `expect` is the message's form.
    std::pair<double, double> pair(const Json& o, const std::string& key, const std::string& ptr,
                                   const char* expect, bool increasing) const {
        const Json& w = need(o, key, ptr);
        if (!w.is_array() || w.size() != 2 || !w[0].is_number() || !w[1].is_number() ||
            (increasing && !(w[1].get<double>() > w[0].get<double>())))
            fail(ptr + "/" + key, std::string("expected ") + expect);
        return {w[0].get<double>(), w[1].get<double>()};
    }
    std::pair<double, double> window(const Json& o, const std::string& ptr) const {
        if (!o.contains("window")) return {0.0, 1e300};
        return pair(o, "window", ptr, "[FROM, TO] in seconds with FROM < TO", true);
    }
};

Reference readReference(const Reader& rd, const Json& j, const std::string& ptr, const fs::path& caseDir) {
    rd.known(j, ptr, {"file", "x", "y", "label"});
    Reference r;
    r.file = rd.text(j, "file", ptr);
    r.x = rd.text(j, "x", ptr);
    r.y = rd.text(j, "y", ptr);
    r.label = rd.text(j, "label", ptr, r.file.c_str());
    if (!isEmbedded(r.file)) {
        const fs::path p = fs::path(r.file).is_absolute() ? fs::path(r.file) : caseDir / r.file;
        if (!fs::exists(p))
            rd.fail(ptr + "/file", "'" + r.file + "' is neither a file of assets/data nor a file next to the case");
        r.file = fs::absolute(p).string();
    }
    return r;
}

Table referenceTable(const Reference& r) { return isEmbedded(r.file) ? embeddedTable(r.file) : readTable(r.file); }

Check readCheck(const Reader& rd, const ValidationCase& c, const Json& j, const std::string& ptr,
                const fs::path& caseDir, const SceneDesc& scene) {
    Check k;
    k.kind = rd.text(j, "kind", ptr);
    k.name = rd.text(j, "name", ptr);
    for (char ch : k.name)
        if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-'))
            rd.fail(ptr + "/name", "use letters, digits, '_' or '-' (it is a file name)");
    k.title = rd.text(j, "title", ptr, k.name.c_str());
    std::tie(k.windowFrom, k.windowTo) = rd.window(j, ptr);
    auto probeOf = [&](const std::string& key, std::optional<ProbeType> type) -> const ProbeDesc& {
        const std::string name = rd.text(j, key, ptr);
        for (const ProbeDesc& p : scene.probes)
            if (p.name == name) {
                if (type && p.type != type)
                    rd.fail(ptr + "/" + key, "probe '" + name + "' is a " + enumName(*p.type) +
                                                 ", not a " + enumName(*type));
                return p;
            }
        rd.fail(ptr + "/" + key, "the scene " + c.scenePath + " has no probe '" + name + "'");
    };
    if (k.kind == "series") {
        rd.known(j, ptr, {"kind", "name", "title", "window", "probe", "x", "y", "x_label", "y_label", "reference",
                          "also", "bands", "smooth", "y_range"});
        k.smooth = rd.number(j, "smooth", ptr, 0.0);
        if (k.smooth < 0) rd.fail(ptr + "/smooth", "must be >= 0");
        if (j.contains("y_range"))
            std::tie(k.yMin, k.yMax) = rd.pair(j, "y_range", ptr, "[MIN, MAX] with MIN < MAX", true);
        const ProbeDesc& p = probeOf("probe", std::nullopt);
        k.probe = p.name;
        k.column = ProbeSet::columnName(*p.type);
        const std::vector<std::string> names = expressionNames(c, k.column);
        k.x = Expression(rd.text(j, "x", ptr), names, rd.file + ": " + ptr + "/x");
        k.y = Expression(rd.text(j, "y", ptr), names, rd.file + ": " + ptr + "/y");
        k.xLabel = rd.text(j, "x_label", ptr, k.x.text().c_str());
        k.yLabel = rd.text(j, "y_label", ptr, k.y.text().c_str());
        k.references.push_back(readReference(rd, rd.need(j, "reference", ptr), ptr + "/reference", caseDir));
        if (j.contains("also")) {
            if (!j.at("also").is_array()) rd.fail(ptr + "/also", "expected an array of references");
            for (size_t i = 0; i < j.at("also").size(); ++i)
                k.references.push_back(readReference(rd, j.at("also")[i], ptr + "/also/" + std::to_string(i), caseDir));
        }
        const Json& bands = rd.need(j, "bands", ptr);
        if (!bands.is_array() || bands.empty()) rd.fail(ptr + "/bands", "expected a non-empty array");
        for (size_t i = 0; i < bands.size(); ++i) {
            const std::string bp = ptr + "/bands/" + std::to_string(i);
            rd.known(bands[i], bp, {"type", "from", "to", "lower", "upper", "level"});
            Band b;
            b.type = rd.text(bands[i], "type", bp);
            if (b.type != "relative" && b.type != "absolute" && b.type != "slope" && b.type != "mean" &&
                b.type != "arrival")
                rd.fail(bp + "/type", "'" + b.type + "' (relative, absolute, slope, mean, arrival)");
            b.from = rd.number(bands[i], "from", bp);
            b.to = rd.number(bands[i], "to", bp);
            if (!(b.to > b.from)) rd.fail(bp + "/to", "must exceed from");
            b.lower = rd.number(bands[i], "lower", bp);
            b.upper = rd.number(bands[i], "upper", bp);
            if (!(b.upper >= b.lower)) rd.fail(bp + "/upper", "must not be below lower");
            if (b.type == "arrival") b.level = rd.number(bands[i], "level", bp);
            k.bands.push_back(b);
        }
    } else if (k.kind == "hydrostatic") {
        rd.known(j, ptr, {"kind", "name", "title", "window", "probe_type", "height_probe", "floor", "above_floor",
                          "below_surface", "band"});
        const std::string probeType = rd.text(j, "probe_type", ptr, "pressure");
        const std::optional<ProbeType> type = enumFromName<ProbeType>(probeType);
        if (type != ProbeType::Pressure && type != ProbeType::WallPressure)
            rd.fail(ptr + "/probe_type", "'" + probeType + "' (pressure, wall_pressure)");
        k.probeType = *type;
        k.heightProbe = probeOf("height_probe", ProbeType::Height).name;
        k.floor = rd.number(j, "floor", ptr, 0.0);
        k.aboveFloor = rd.number(j, "above_floor", ptr, 1.0);
        k.belowSurface = rd.number(j, "below_surface", ptr, 3.0);
        k.band = rd.number(j, "band", ptr);
        if (!(k.band > 0)) rd.fail(ptr + "/band", "must be > 0");
        bool any = false;
        for (const ProbeDesc& p : scene.probes) any |= p.type == k.probeType;
        if (!any) rd.fail(ptr + "/probe_type", "the scene has no " + probeType + " probe");
    } else if (k.kind == "profile") {
        rd.known(j, ptr, {"kind", "name", "title", "window", "probe", "band", "layer_spacing"});
        k.probe = probeOf("probe", ProbeType::WallProfile).name;
        k.band = rd.number(j, "band", ptr);
        std::tie(k.spacingLower, k.spacingUpper) =
            rd.pair(j, "layer_spacing", ptr, "[LOWER, UPPER] in spacings", false);
    } else if (k.kind == "value") {
        rd.known(j, ptr, {"kind", "name", "title", "window", "source", "value", "reduce", "lower", "upper",
                          "y_label"});
        k.source = rd.text(j, "source", ptr);
        if (k.source.rfind("metrics:", 0) == 0) {
            k.column = k.source.substr(8);
            if (k.column.empty()) rd.fail(ptr + "/source", "metrics:COLUMN names a column of metrics.csv");
        } else if (k.source.rfind("probe:", 0) == 0) {
            const std::string name = k.source.substr(6);
            const ProbeDesc* found = nullptr;
            for (const ProbeDesc& p : scene.probes)
                if (p.name == name) found = &p;
            if (!found || found->type == ProbeType::WallProfile)
                rd.fail(ptr + "/source", "the scene has no probe '" + name + "' with a time series");
            k.probe = name;
            k.column = ProbeSet::columnName(*found->type);
        } else {
            rd.fail(ptr + "/source", "'" + k.source + "' (metrics:COLUMN or probe:NAME)");
        }
        k.value = Expression(rd.text(j, "value", ptr, "v"), expressionNames(c, k.column),
                             rd.file + ": " + ptr + "/value");
        k.yLabel = rd.text(j, "y_label", ptr, k.value.text().c_str());
        k.reduce = rd.text(j, "reduce", ptr, "mean");
        if (k.reduce != "mean" && k.reduce != "max" && k.reduce != "min" && k.reduce != "last")
            rd.fail(ptr + "/reduce", "'" + k.reduce + "' (mean, max, min, last)");
        k.lower = rd.number(j, "lower", ptr);
        k.upper = rd.number(j, "upper", ptr);
        if (!(k.upper >= k.lower)) rd.fail(ptr + "/upper", "must not be below lower");
    } else {
        rd.fail(ptr + "/kind", "'" + k.kind + "' (series, hydrostatic, profile, value)");
    }
    return k;
}

}  // namespace

std::vector<std::string> expressionNames(const ValidationCase& c, const std::string& column) {
    std::vector<std::string> names = {"t", "v", "g", "rho0", "dp", "c0", "M", "N"};
    if (!column.empty()) names.push_back(column);
    for (const auto& [k, v] : c.constants) names.push_back(k);
    return names;
}

ValidationCase loadValidationCase(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(path + ": cannot read the case file");
    Json doc;
    try {
        doc = Json::parse(in, nullptr, true, true);
    } catch (const Json::parse_error& e) {
        throw Error(path + ": not valid JSON: " + e.what());
    }
    const Reader rd{path};
    rd.known(doc, "", {"case", "title", "description", "scene", "set", "constants", "resolutions", "checks"});
    ValidationCase c;
    c.path = fs::absolute(path).string();
    c.name = rd.text(doc, "case", "");
    c.title = rd.text(doc, "title", "", c.name.c_str());
    c.description = rd.text(doc, "description", "", "");
    const fs::path dir = fs::path(c.path).parent_path();
    const std::string scene = rd.text(doc, "scene", "");
    c.scenePath = (fs::path(scene).is_absolute() ? fs::path(scene) : dir / scene).lexically_normal().string();
    if (!fs::exists(c.scenePath)) rd.fail("/scene", "no such file: " + c.scenePath);
    auto stringList = [&](const Json& j, const std::string& ptr) {
        std::vector<std::string> v;
        if (!j.is_array()) rd.fail(ptr, "expected an array of \"key=value\" strings");
        for (size_t i = 0; i < j.size(); ++i) {
            if (!j[i].is_string() || j[i].get<std::string>().find('=') == std::string::npos)
                rd.fail(ptr + "/" + std::to_string(i), "expected \"key=value\"");
            v.push_back(j[i].get<std::string>());
        }
        return v;
    };
    if (doc.contains("set")) c.set = stringList(doc.at("set"), "/set");
    if (doc.contains("constants")) {
        const Json& k = doc.at("constants");
        if (!k.is_object()) rd.fail("/constants", "expected an object of numbers");
        for (auto it = k.begin(); it != k.end(); ++it) {
            if (!it.value().is_number()) rd.fail("/constants/" + it.key(), "expected a number");
            c.constants[it.key()] = it.value().get<double>();
        }
    }
    const Json& res = rd.need(doc, "resolutions", "");
    if (!res.is_array() || res.empty()) rd.fail("/resolutions", "expected a non-empty array");
    for (size_t i = 0; i < res.size(); ++i) {
        const std::string ptr = "/resolutions/" + std::to_string(i);
        rd.known(res[i], ptr, {"name", "level", "set"});
        Resolution r;
        r.name = rd.text(res[i], "name", ptr);
        r.level = rd.text(res[i], "level", ptr);
        if (r.level != "coarse" && r.level != "fine") rd.fail(ptr + "/level", "'" + r.level + "' (coarse, fine)");
        if (res[i].contains("set")) r.set = stringList(res[i].at("set"), ptr + "/set");
        for (const Resolution& o : c.resolutions)
            if (o.name == r.name) rd.fail(ptr + "/name", "duplicate resolution '" + r.name + "'");
        c.resolutions.push_back(r);
    }
    // The checks name probes: read them against the scene (the first resolution's overrides).
    std::vector<std::string> overrides = c.set;
    for (const std::string& s : c.resolutions.front().set) overrides.push_back(s);
    const SceneDesc sceneDesc = loadScene(c.scenePath, overrides);
    const Json& checks = rd.need(doc, "checks", "");
    if (!checks.is_array() || checks.empty()) rd.fail("/checks", "expected a non-empty array");
    for (size_t i = 0; i < checks.size(); ++i) {
        Check k = readCheck(rd, c, checks[i], "/checks/" + std::to_string(i), dir, sceneDesc);
        for (const Check& o : c.checks)
            if (o.name == k.name) rd.fail("/checks/" + std::to_string(i) + "/name", "duplicate check '" + k.name + "'");
        c.checks.push_back(std::move(k));
    }
    return c;
}

namespace {

// [SECTION] evaluating a run ------------------------------------------------------------------------

// One measured quantity of a check against its band.
struct Item {
    std::string what;
    std::string tag;  // a short name for the convergence table ("T 1-3", "k = 1", "impact")
    double value = NAN, lower = NAN, upper = NAN;  // lower/upper NaN: reported, not held
    double valueMax = NAN;                         // a range of values (pointwise bands): [value, valueMax]
    bool percent = false;
    bool held() const { return std::isfinite(lower) || std::isfinite(upper); }
    bool pass() const {
        const double hi = std::isfinite(valueMax) ? valueMax : value;
        return std::isfinite(value) && !(value < lower - 1e-12) && !(hi > upper + 1e-12);
    }
};

struct CheckResult {
    std::vector<Item> items;
    std::vector<double> x, y;  // the curve drawn (dimensionless)
    std::string note;          // why there is no data
    bool pass(bool completed) const {
        if (!completed || items.empty()) return false;
        for (const Item& i : items)
            if (i.held() && !i.pass()) return false;
        return true;
    }
};

struct Run {
    const ValidationCase* vc = nullptr;
    const Resolution* res = nullptr;
    MethodSpec method;
    SceneDesc scene;
    std::vector<std::string> overrides;
    std::string dir;
    std::string status = "not run", message;
    double wall = 0, time = 0;
    long steps = 0, particles = 0;
    std::string device, commit;            // as run.json records them
    bool reused = false;                   // evaluated from an earlier run (--reuse)
    std::map<std::string, double> values;  // the expression names of the run
    std::vector<CheckResult> results;      // one per check
    bool completed() const { return status == "completed"; }
};

std::string itemRange(const Item& i) {
    auto v = [&](double x) { return i.percent ? fmt("%+.1f %%", 100 * x) : fmt("%.4g", x); };
    if (!std::isfinite(i.value)) return "—";
    return std::isfinite(i.valueMax) && i.valueMax != i.value ? v(i.value) + " … " + v(i.valueMax) : v(i.value);
}

// The held item furthest outside its band (or, when all pass, nearest to leaving it), in units
// of the band's width.
const Item* worstItem(const CheckResult& r) {
    const Item* worst = nullptr;
    double score = -INFINITY;
    for (const Item& i : r.items) {
        if (!i.held()) continue;
        const double hi = std::isfinite(i.valueMax) ? i.valueMax : i.value;
        const double width = std::isfinite(i.lower) && std::isfinite(i.upper) && i.upper > i.lower ? i.upper - i.lower : 1.0;
        double s = std::isfinite(i.value) ? -INFINITY : INFINITY;
        if (std::isfinite(i.lower)) s = std::max(s, (i.lower - i.value) / width);
        if (std::isfinite(i.upper)) s = std::max(s, (hi - i.upper) / width);
        if (!std::isfinite(i.value)) s = INFINITY;
        if (!worst || s > score) worst = &i, score = s;
    }
    return worst;
}

std::string bandText(const Item& i) {
    auto v = [&](double x) { return i.percent ? fmt("%+.1f %%", 100 * x) : fmt("%.4g", x); };
    if (!i.held()) return "reported";
    if (std::isfinite(i.lower) && std::isfinite(i.upper)) return "[" + v(i.lower) + ", " + v(i.upper) + "]";
    return std::isfinite(i.lower) ? "≥ " + v(i.lower) : "≤ " + v(i.upper);
}

// A probe's or metrics.csv's series: (time, value).
std::pair<std::vector<double>, std::vector<double>> seriesOf(const Run& r, const std::string& probe,
                                                             const std::string& column) {
    const std::string path = probe.empty() ? r.dir + "/metrics.csv" : r.dir + "/probes/" + probe + ".csv";
    if (!fs::exists(path)) return {};
    const Table t = readTable(path);
    return {t.column("time"), t.column(column)};
}

// The first x at which y reaches `level` (linear between samples); NaN when it never does.
double firstReaching(const std::vector<double>& x, const std::vector<double>& y, double level) {
    for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
        if (!(y[i] >= level)) continue;
        if (i > 0 && std::isfinite(y[i - 1]) && y[i] > y[i - 1])
            return x[i - 1] + (x[i] - x[i - 1]) * (level - y[i - 1]) / (y[i] - y[i - 1]);
        return x[i];
    }
    return NAN;
}

// A reference sorted by x (digitised curves are not always in order).
std::pair<std::vector<double>, std::vector<double>> sortedReference(const Reference& ref) {
    const Table t = referenceTable(ref);
    std::vector<double> x = t.column(ref.x), y = t.column(ref.y);
    if (x.empty() || y.empty())
        throw Error(ref.file + ": no columns '" + ref.x + "' and '" + ref.y + "'");
    std::vector<size_t> order(x.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x[a] < x[b]; });
    std::vector<double> sx, sy;
    for (size_t i : order) sx.push_back(x[i]), sy.push_back(y[i]);
    return {sx, sy};
}

CheckResult evaluateSeries(const Check& k, const Run& r) {
    CheckResult out;
    const std::string& column = k.column;
    const auto [t, v] = seriesOf(r, k.probe, column);
    std::map<std::string, double> vals = r.values;
    for (size_t i = 0; i < t.size() && i < v.size(); ++i) {
        if (t[i] < k.windowFrom || t[i] > k.windowTo) continue;
        vals["t"] = t[i], vals["v"] = v[i], vals[column] = v[i];
        out.x.push_back(k.x(vals));
        out.y.push_back(std::isfinite(v[i]) ? k.y(vals) : NAN);
    }
    if (out.x.empty()) {
        out.note = "no samples";
        return out;
    }
    if (k.smooth > 0) {
        // A centred moving average over `smooth` of x (a sensor's finite response; the reference
        // is a measurement, not a point value), dry samples left out.
        std::vector<double> y(out.y.size(), NAN);
        size_t lo = 0, hi = 0;
        double sum = 0;
        long n = 0;
        for (size_t i = 0; i < out.x.size(); ++i) {
            while (hi < out.x.size() && out.x[hi] <= out.x[i] + 0.5 * k.smooth) {
                if (std::isfinite(out.y[hi])) sum += out.y[hi], ++n;
                ++hi;
            }
            while (out.x[lo] < out.x[i] - 0.5 * k.smooth) {
                if (std::isfinite(out.y[lo])) sum -= out.y[lo], --n;
                ++lo;
            }
            if (std::isfinite(out.y[i]) && n > 0) y[i] = sum / n;
        }
        out.y = y;
    }
    const auto [rx, ry] = sortedReference(k.references.front());
    // The simulated curve with its NaN (dry) samples left out, for interpolation.
    std::vector<double> sx, sy;
    for (size_t i = 0; i < out.x.size(); ++i)
        if (std::isfinite(out.y[i])) sx.push_back(out.x[i]), sy.push_back(out.y[i]);
    for (const Band& b : k.bands) {
        Item it;
        it.lower = b.lower, it.upper = b.upper;
        const std::string range = fmt("%.3g", b.from) + "–" + fmt("%.3g", b.to);
        if (b.type == "relative" || b.type == "absolute") {
            it.percent = b.type == "relative";
            it.what = (it.percent ? "relative error at the data in " : "error at the data in ") + range;
            it.tag = range;
            double lo = INFINITY, hi = -INFINITY;
            int n = 0;
            for (size_t i = 0; i < rx.size(); ++i) {
                if (rx[i] < b.from || rx[i] > b.to) continue;
                const double s = interpolate(sx, sy, rx[i]);
                const double e = it.percent ? s / ry[i] - 1 : s - ry[i];
                if (!std::isfinite(e)) {  // the run does not cover the point: a failure
                    lo = hi = NAN;
                    break;
                }
                lo = std::min(lo, e), hi = std::max(hi, e), ++n;
            }
            if (n > 0 && std::isfinite(lo)) it.value = lo, it.valueMax = hi;
        } else if (b.type == "slope") {
            it.percent = true;
            it.what = "mean slope against the data's in " + range;
            it.tag = "slope";
            const double ss = interpolate(sx, sy, b.to) - interpolate(sx, sy, b.from);
            const double sr = interpolate(rx, ry, b.to) - interpolate(rx, ry, b.from);
            it.value = ss / sr - 1;
        } else if (b.type == "mean") {
            it.percent = true;
            it.what = "mean against the data's in " + range;
            it.tag = "mean " + range;
            it.value = meanOver(sy, sx, b.from, b.to) / meanOver(ry, rx, b.from, b.to) - 1;
        } else {  // arrival
            it.what = "x where y first reaches " + fmt("%.3g", b.level) + " minus the data's in " + range;
            it.tag = "reaching " + fmt("%.3g", b.level);
            auto within = [&](const std::vector<double>& x, const std::vector<double>& y) {
                std::vector<double> a, c;
                for (size_t i = 0; i < x.size(); ++i)
                    if (x[i] >= b.from && x[i] <= b.to) a.push_back(x[i]), c.push_back(y[i]);
                return firstReaching(a, c, b.level);
            };
            it.value = within(out.x, out.y) - within(rx, ry);
        }
        out.items.push_back(it);
    }
    return out;
}

CheckResult evaluateHydrostatic(const Check& k, const Run& r) {
    CheckResult out;
    const auto [ht, hv] = seriesOf(r, k.heightProbe, "height");
    if (ht.empty()) {
        out.note = "no height samples";
        return out;
    }
    const double dp = r.scene.fluid.spacing, rho0 = r.scene.fluid.restDensity, g = length(r.scene.fluid.gravity);
    for (const ProbeDesc& p : r.scene.probes) {
        if (p.type != k.probeType) continue;
        const auto [tt, pv] = seriesOf(r, p.name, "pressure");
        double sum = 0, hsum = 0;
        long n = 0;
        for (size_t i = 0; i < tt.size() && i < pv.size() && i < hv.size(); ++i) {
            if (tt[i] < k.windowFrom || tt[i] > k.windowTo || !std::isfinite(pv[i]) || !std::isfinite(hv[i])) continue;
            const double H = hv[i] - k.floor;
            sum += (pv[i] - rho0 * g * (hv[i] - p.position.z)) / (rho0 * g * H);
            hsum += hv[i], ++n;
        }
        if (!n) continue;
        const double e = sum / n, h = hsum / n, z = p.position.z - k.floor;
        Item it;
        it.percent = true;
        it.value = e;
        it.what = p.name + fmt(" at %.2f dp", z / dp);
        it.tag = fmt("z %.3g dp", z / dp);
        // Held from aboveFloor spacings above the floor to belowSurface below the surface.
        if (z >= k.aboveFloor * dp - 1e-6 && h - p.position.z >= k.belowSurface * dp - 1e-6)
            it.lower = -k.band, it.upper = k.band;
        out.items.push_back(it);
        out.x.push_back(z / dp);
        out.y.push_back(100 * e);
    }
    if (out.items.empty())
        out.note = std::string("no wet ") + enumName(k.probeType) + " samples in the window";
    return out;
}

CheckResult evaluateProfile(const Check& k, const Run& r) {
    CheckResult out;
    const Table m = readTable(r.dir + "/metrics.csv");
    const std::vector<double> t = m.column("time");
    auto windowMean = [&](const std::string& column) {
        return meanOver(m.column(column), t, k.windowFrom, k.windowTo);
    };
    for (int c = 1; c <= 6; ++c) {
        Item it;
        it.percent = true;
        it.what = "count within " + std::to_string(c) + " dp against the rest density's minus 1";
        it.tag = "k = " + std::to_string(c);
        it.value = windowMean(k.probe + "_count_" + std::to_string(c) + "dp") - 1;
        it.lower = -k.band, it.upper = k.band;
        out.items.push_back(it);
    }
    Item s;
    s.what = "layer spacing [dp]";
    s.tag = "layers [dp]";
    s.value = windowMean(k.probe + "_layer_spacing");
    s.lower = k.spacingLower, s.upper = k.spacingUpper;
    out.items.push_back(s);
    const ProfileMean pm = readProfileMean(r.dir + "/profiles.csv", k.probe, k.windowFrom);
    out.x = pm.d, out.y = pm.density;
    return out;
}

CheckResult evaluateValue(const Check& k, const Run& r) {
    CheckResult out;
    const auto [t, v] = seriesOf(r, k.probe, k.column);
    if (v.empty()) {
        out.note = "no column '" + k.column + "'";
        return out;
    }
    std::map<std::string, double> vals = r.values;
    std::vector<double> in;
    for (size_t i = 0; i < t.size() && i < v.size(); ++i) {
        vals["t"] = t[i], vals["v"] = v[i], vals[k.column] = v[i];
        const double y = k.value(vals);
        out.x.push_back(t[i]), out.y.push_back(y);
        if (t[i] >= k.windowFrom && t[i] <= k.windowTo && std::isfinite(y)) in.push_back(y);
    }
    Item it;
    it.what = k.reduce + " of " + (k.value.text() == "v" ? k.column : k.value.text());
    it.lower = k.lower, it.upper = k.upper;
    if (!in.empty()) {
        if (k.reduce == "mean") it.value = std::accumulate(in.begin(), in.end(), 0.0) / in.size();
        if (k.reduce == "max") it.value = *std::max_element(in.begin(), in.end());
        if (k.reduce == "min") it.value = *std::min_element(in.begin(), in.end());
        if (k.reduce == "last") it.value = in.back();
    }
    out.items.push_back(it);
    return out;
}

CheckResult evaluate(const Check& k, const Run& r) {
    if (!fs::exists(r.dir + "/metrics.csv")) {
        CheckResult out;
        out.note = "no metrics.csv";
        return out;
    }
    if (k.kind == "series") return evaluateSeries(k, r);
    if (k.kind == "hydrostatic") return evaluateHydrostatic(k, r);
    if (k.kind == "profile") return evaluateProfile(k, r);
    return evaluateValue(k, r);
}

// [SECTION] running -------------------------------------------------------------------------------

std::string caseFolder(const ValidateOptions& o) {
    if (!o.caseDir.empty()) return o.caseDir;
    if (fs::is_directory("assets/scenes/validation")) return "assets/scenes/validation";
    return std::string(ORILLA_SOURCE_DIR) + "/assets/scenes/validation";
}

std::vector<std::string> casePaths(const ValidateOptions& o) {
    const std::string dir = caseFolder(o);
    std::vector<std::string> out;
    if (o.cases.empty()) {
        if (!fs::is_directory(dir)) throw Error("--cases: no folder " + dir);
        for (const auto& e : fs::directory_iterator(dir)) {
            const std::string n = e.path().filename().string();
            if (n.size() > 10 && n.substr(n.size() - 10) == ".case.json") out.push_back(e.path().string());
        }
        std::sort(out.begin(), out.end());
        if (out.empty()) throw Error("--cases: no *.case.json in " + dir);
        return out;
    }
    for (const std::string& c : o.cases) {
        if (c.find('/') != std::string::npos || (c.size() > 5 && c.substr(c.size() - 5) == ".json")) {
            out.push_back(c);
            continue;
        }
        const std::string p = dir + "/" + c + ".case.json";
        if (!fs::exists(p)) throw Error("case '" + c + "': no " + p + " (orilla validate --list shows the cases)");
        out.push_back(p);
    }
    return out;
}

void bindRunValues(Run& r, const ValidationCase& c) {
    r.values = c.constants;
    r.values["g"] = length(r.scene.fluid.gravity);
    r.values["rho0"] = r.scene.fluid.restDensity;
    r.values["dp"] = r.scene.fluid.spacing;
    r.values["c0"] = NAN, r.values["M"] = NAN, r.values["N"] = NAN;
    std::ifstream in(r.dir + "/run.json");
    if (!in) return;
    try {
        const Json info = Json::parse(in);
        const double n = info.value("fluid_particles", 0.0);
        const Json& d = info.at("derived");
        r.values["N"] = n;
        r.values["M"] = n * d.value("mass", 0.0);
        r.values["c0"] = d.value("sound_speed", 0.0);
        r.status = info.value("status", std::string("unknown"));
        if (r.message.empty()) r.message = info.value("message", std::string());
        r.steps = info.value("steps", 0l);
        r.time = info.value("time", 0.0);
        r.particles = long(n);
        r.device = info.value("device", std::string());
        if (r.wall == 0) r.wall = info.value("wall_seconds", 0.0);
        r.commit = info.value("commit", std::string("not recorded"));
    } catch (const std::exception&) {
        r.status = "run.json unreadable";
    }
}

// A finished run (completed or diverged) with the same effective parameters (its params.json)
// in the run's folder — wherever the scene file was (a GPU node's copy of the tree, say).
bool finishedBefore(const Run& r) {
    std::ifstream in(r.dir + "/run.json"), params(r.dir + "/params.json");
    if (!in || !params || !fs::exists(r.dir + "/metrics.csv")) return false;
    try {
        const Json info = Json::parse(in);
        const std::string status = info.value("status", std::string());
        return (status == "completed" || status == "diverged") && Json::parse(params) == sceneToJson(r.scene);
    } catch (const std::exception&) {
        return false;
    }
}

// [SECTION] the report ----------------------------------------------------------------------------

// Methods by colour (the same colour for a method whatever the list), resolutions (coarse to
// fine) by line: dashed, thin, thick.
render::PlotSeries curveStyle(const MethodSpec& m, int resolution, int resolutions) {
    render::PlotSeries s;
    s.color = render::seriesColor(methodIndex(m));
    const int rank = resolutions - 1 - resolution;  // 0 = the finest
    s.dashed = rank >= 2 || (resolutions == 2 && rank == 1);
    s.weight = rank == 0 ? 2 : 1;
    return s;
}

struct CaseRuns {
    const ValidationCase* vc;
    std::vector<const Resolution*> resolutions;
    std::vector<Run*> runs;  // resolution-major, then method
};

std::string csvCell(double v) { return std::isfinite(v) ? fmt("%.9g", v) : ""; }
// summary.csv is read back by plain CSV readers (app/table.h): no commas inside a cell.
std::string csvText(std::string s) {
    std::replace(s.begin(), s.end(), ',', ';');
    return s;
}

void writeCheckFiles(const std::string& out, const CaseRuns& cr, size_t ci, const std::vector<MethodSpec>& methods,
                     std::vector<std::string>& images) {
    const Check& k = cr.vc->checks[ci];
    const std::string base = cr.vc->name + "/" + k.name;
    // The CSV behind the plot: long form, one row per point.
    std::ostringstream csv;
    csv << "# orilla validate, case " << cr.vc->name << ", check " << k.name << " (" << k.kind << ")\n";
    csv << "series,resolution,method,x,y\n";
    render::PlotSpec spec;
    spec.title = cr.vc->name + ": " + k.title;
    spec.width = 1000, spec.height = 600;
    if (k.kind == "series") {
        spec.xLabel = k.xLabel, spec.yLabel = k.yLabel;
        if (std::isfinite(k.yMin)) spec.yMin = k.yMin, spec.yMax = k.yMax;
        for (size_t i = 0; i < k.references.size(); ++i) {
            const auto [rx, ry] = sortedReference(k.references[i]);
            render::PlotSeries s;
            s.label = k.references[i].label;
            s.x = rx, s.y = ry;
            s.color = i == 0 ? render::Rgb{0, 0, 0} : render::Rgb{120, 120, 120};
            s.line = false, s.markers = true;
            spec.series.push_back(s);
            for (size_t p = 0; p < rx.size(); ++p)
                csv << "reference:" << k.references[i].label << ",,," << csvCell(rx[p]) << "," << csvCell(ry[p]) << "\n";
        }
    } else if (k.kind == "hydrostatic") {
        spec.xLabel = "height above the floor [spacings]";
        spec.yLabel = "(p - rho0 g (h - z)) / (rho0 g H) [%]";
        spec.yReference = 0.0;
    } else if (k.kind == "profile") {
        spec.xLabel = "distance from the wall [spacings]";
        spec.yLabel = "number density n(d) / n0";
        spec.yReference = 1.0;
    } else {
        spec.xLabel = "t [s]";
        spec.yLabel = k.yLabel;
    }
    const int nr = int(cr.resolutions.size());
    for (int ri = 0; ri < nr; ++ri)
        for (size_t mi = 0; mi < methods.size(); ++mi) {
            const Run& r = *cr.runs[ri * methods.size() + mi];
            const CheckResult& res = r.results[ci];
            render::PlotSeries s = curveStyle(methods[mi], ri, nr);
            s.label = methods[mi].label + ", " + r.res->name + (r.completed() ? "" : " (" + r.status + ")");
            s.x = res.x, s.y = res.y;
            if (k.kind == "hydrostatic") s.markers = true;
            spec.series.push_back(s);
            for (size_t p = 0; p < res.x.size(); ++p)
                csv << "run," << r.res->name << "," << methods[mi].label << "," << csvCell(res.x[p]) << ","
                    << csvCell(res.y[p]) << "\n";
        }
    if (k.kind == "hydrostatic" || k.kind == "value") {
        // The band as two grey dashed lines over the data's x range.
        double lo = NAN, hi = NAN, x0 = INFINITY, x1 = -INFINITY;
        for (const render::PlotSeries& s : spec.series)
            for (double x : s.x)
                if (std::isfinite(x)) x0 = std::min(x0, x), x1 = std::max(x1, x);
        if (k.kind == "hydrostatic") lo = -100 * k.band, hi = 100 * k.band;
        else lo = k.lower, hi = k.upper;
        if (std::isfinite(x0))
            for (double b : {lo, hi}) {
                render::PlotSeries s;
                s.label = b == lo ? "band" : "";
                s.x = {x0, x1}, s.y = {b, b};
                s.color = render::Rgb{150, 150, 150};
                s.dashed = true;
                spec.series.push_back(s);
            }
        if (k.kind == "hydrostatic") {
            // Symmetric about 0, wide enough for every point (an outlier is the finding, not to be
            // clipped) and at least twice the band.
            double reach = 2 * 100 * k.band;
            for (const render::PlotSeries& s : spec.series)
                for (double y : s.y)
                    if (std::isfinite(y)) reach = std::max(reach, 1.1 * std::fabs(y));
            spec.yMin = -reach, spec.yMax = reach;
        }
    }
    fs::create_directories(fs::path(out) / cr.vc->name);
    writeFileAtomic(out + "/" + base + ".csv", csv.str());
    render::writePng(out + "/" + base + ".png", render::plot(spec));
    images.push_back(base + ".png");
}

void writeReport(const std::string& out, const ValidateOptions& o, const std::vector<CaseRuns>& cases,
                 const std::vector<MethodSpec>& methods, const std::string& device, double wall) {
    std::ostringstream r, summary;
    summary << "case,check,resolution,method,status,item,value,value_max,lower,upper,pass\n";
    r << "# orilla validate\n\n";
    r << today() << ", commit " << buildCommit() << ", " << device << "; resolution " << o.resolution
      << "; methods";
    for (const MethodSpec& m : methods) r << " " << m.label;
    for (const std::string& s : o.overrides) r << "; `--set " << s << "`";
    r << fmt("; %.0f s of wall time in this invocation.", wall);
    std::set<std::string> commits;
    for (const CaseRuns& cr : cases)
        for (const Run* run : cr.runs) commits.insert(run->commit);
    if (commits.size() != 1 || *commits.begin() != buildCommit()) {
        r << " Runs from commit" << (commits.size() > 1 ? "s" : "");
        for (const std::string& c : commits) r << " " << c;
        r << " (--reuse).";
    }
    r << "\n\n";
    r << "Each check compares a run with data measured by others (or an exact solution) inside a pass band "
         "written in the case file (assets/scenes/validation/, docs/validation.md). A failing check is a result: "
         "it is reported here and does not fail the command.\n\n";
    r << "## Summary\n\n| case | check | resolution |";
    for (const MethodSpec& m : methods) r << " " << m.label << " |";
    r << "\n|---|---|---|";
    for (size_t i = 0; i < methods.size(); ++i) r << "---|";
    r << "\n";
    int passed = 0, total = 0;
    for (const CaseRuns& cr : cases)
        for (size_t ci = 0; ci < cr.vc->checks.size(); ++ci)
            for (size_t ri = 0; ri < cr.resolutions.size(); ++ri) {
                r << "| " << cr.vc->name << " | " << cr.vc->checks[ci].name << " | " << cr.resolutions[ri]->name << " |";
                for (size_t mi = 0; mi < methods.size(); ++mi) {
                    const Run& run = *cr.runs[ri * methods.size() + mi];
                    const CheckResult& res = run.results[ci];
                    const bool ok = res.pass(run.completed());
                    passed += ok, ++total;
                    r << " " << (ok ? "pass" : run.completed() ? "**fail**" : "**" + run.status + "**") << " |";
                }
                r << "\n";
            }
    r << "\n" << passed << " of " << total << " checks pass.\n\n";
    for (const CaseRuns& cr : cases) {
        const ValidationCase& vc = *cr.vc;
        r << "## " << vc.title << "\n\n";
        if (!vc.description.empty()) r << vc.description << "\n\n";
        r << "Case `" << fs::path(vc.path).filename().string() << "`, scene `" << fs::path(vc.scenePath).filename().string()
          << "`.\n\n| resolution | method | particles | steps | simulated | wall | device, commit | status |\n"
             "|---|---|---|---|---|---|---|---|\n";
        for (const Run* run : cr.runs)
            r << "| " << run->res->name << " | " << run->method.label << " | " << run->particles << " | " << run->steps
              << " | " << fmt("%.3f s", run->time) << " | " << (run->wall > 0 ? fmt("%.1f s", run->wall) : "not recorded")
              << " | " << run->device << ", " << run->commit << " | " << run->status
              << (run->message.empty() ? "" : ": " + run->message) << " |\n";
        r << "\n";
        std::vector<std::string> images;
        for (size_t ci = 0; ci < vc.checks.size(); ++ci) {
            const Check& k = vc.checks[ci];
            writeCheckFiles(out, cr, ci, methods, images);
            r << "### " << k.title << " (`" << k.name << "`, " << k.kind << ")\n\n";
            r << "![" << k.title << "](" << images.back() << ")\n\n";
            r << "Data: [" << vc.name << "/" << k.name << ".csv](" << vc.name << "/" << k.name << ".csv)";
            if (k.kind == "series") r << "; reference: " << k.references.front().label;
            if (k.smooth > 0) r << fmt("; the simulated curve is a moving average over %.3g of x", k.smooth);
            if (k.windowFrom > 0 || k.windowTo < 1e299)
                r << fmt("; window %.3g", k.windowFrom) << fmt("–%.3g s", std::min(k.windowTo, 1e9));
            r << ".\n\n";
            // Convergence at a glance: per method and resolution, the quantity nearest to (or
            // furthest outside) its band.
            r << "Per method and resolution, the quantity furthest outside its band (✗), or nearest to its edge:\n\n";
            r << "| method |";
            for (const Resolution* res : cr.resolutions) r << " " << res->name << " |";
            r << "\n|---|";
            for (size_t i = 0; i < cr.resolutions.size(); ++i) r << "---|";
            r << "\n";
            for (size_t mi = 0; mi < methods.size(); ++mi) {
                r << "| " << methods[mi].label << " |";
                for (size_t ri = 0; ri < cr.resolutions.size(); ++ri) {
                    const Run& run = *cr.runs[ri * methods.size() + mi];
                    const Item* w = worstItem(run.results[ci]);
                    r << " " << (w ? itemRange(*w) + (w->tag.empty() ? "" : " (" + w->tag + ")") + (w->pass() ? "" : " ✗") : "—")
                      << (run.completed() ? "" : " (" + run.status + ")") << " |";
                }
                r << "\n";
            }
            r << "\n| resolution | method | quantity | measured | band | |\n|---|---|---|---|---|---|\n";
            for (const Run* run : cr.runs) {
                const CheckResult& res = run->results[ci];
                if (res.items.empty()) {
                    r << "| " << run->res->name << " | " << run->method.label << " | — | " << res.note << " | | **fail** |\n";
                    summary << vc.name << "," << k.name << "," << run->res->name << "," << run->method.label << ","
                            << run->status << "," << csvText(res.note) << ",,,,,fail\n";
                }
                for (const Item& it : res.items) {
                    r << "| " << run->res->name << " | " << run->method.label << " | " << it.what << " | " << itemRange(it)
                      << " | " << bandText(it) << " | "
                      << (!it.held() ? "" : it.pass() ? "pass" : "**fail**") << " |\n";
                    summary << vc.name << "," << k.name << "," << run->res->name << "," << run->method.label << ","
                            << run->status << "," << csvText(it.what) << "," << csvCell(it.value) << ","
                            << csvCell(it.valueMax) << "," << csvCell(it.lower) << "," << csvCell(it.upper) << ","
                            << (!it.held() ? "reported" : it.pass() ? "pass" : "fail") << "\n";
                }
            }
            r << "\n";
        }
    }
    writeFileAtomic(out + "/summary.csv", summary.str());
    writeFileAtomic(out + "/report.md", r.str());
}

}  // namespace

// --resolution: a comma-separated list of levels (coarse, fine), all, or resolution names.
bool selected(const std::string& list, const Resolution& r) {
    std::stringstream ss(list);
    for (std::string item; std::getline(ss, item, ',');)
        if (item == "all" || item == r.level || item == r.name) return true;
    return false;
}

// [SECTION] options and the command ------------------------------------------------------------------

ValidateOptions parseValidateOptions(int argc, char** argv) {
    ValidateOptions o;
    o.methods = defaultValidateMethods();
    Args a(argc, argv, 2);
    while (!a.done()) {
        const std::string flag = a.next();
        if (flag == "--methods") {
            o.methods = splitMethodList(a.value(flag));
        } else if (flag == "--backend") {
            o.backend = a.value(flag);
        } else if (flag == "--resolution") {
            o.resolution = a.value(flag);
            if (o.resolution.empty() || o.resolution.front() == ',' || o.resolution.back() == ',' ||
                o.resolution.find(",,") != std::string::npos)
                throw UsageError("--resolution: '" + o.resolution + "' (coarse, fine, all, or resolution names, "
                                 "comma-separated)");
        } else if (flag == "--out") {
            o.outDir = a.value(flag);
        } else if (flag == "--cases") {
            o.caseDir = a.value(flag);
        } else if (flag == "--set") {
            const std::string v = a.value(flag);
            if (v.find('=') == std::string::npos) throw UsageError("--set: expected key=value, got '" + v + "'");
            o.overrides.push_back(v);
        } else if (flag == "--quiet") {
            o.quiet = true;
        } else if (flag == "--list") {
            o.list = true;
        } else if (flag == "--reuse") {
            o.reuse = true;
        } else if (!flag.empty() && flag[0] == '-') {
            throw UsageError("unknown option '" + flag + "'");
        } else {
            o.cases.push_back(flag);
        }
    }
    parseMethodSpecs(o.methods);  // fails early on an unknown method
    return o;
}

int validateCommand(const ValidateOptions& o) {
    const double wall0 = wallSeconds();
    // Everything that can fail on input fails before an output exists.
    std::vector<ValidationCase> cases;
    for (const std::string& p : casePaths(o)) cases.push_back(loadValidationCase(p));
    if (o.list) {
        for (const ValidationCase& c : cases) {
            std::printf("%-20s %s\n", c.name.c_str(), c.title.c_str());
            for (const Resolution& r : c.resolutions) std::printf("    %-10s %s\n", r.name.c_str(), r.level.c_str());
        }
        return 0;
    }
    const std::vector<MethodSpec> methods = parseMethodSpecs(o.methods);
    std::vector<Run> runs;
    std::vector<CaseRuns> plan;
    for (const ValidationCase& c : cases) {
        CaseRuns cr{&c, {}, {}};
        for (const Resolution& res : c.resolutions)
            if (selected(o.resolution, res)) cr.resolutions.push_back(&res);
        if (cr.resolutions.empty()) {
            if (!o.quiet) std::fprintf(stderr, "orilla validate: %s has no %s resolution\n", c.name.c_str(), o.resolution.c_str());
            continue;
        }
        for (const Resolution* res : cr.resolutions)
            for (const MethodSpec& m : methods) {
                Run r;
                r.vc = &c, r.res = res, r.method = m;
                r.overrides = c.set;
                for (const std::string& s : res->set) r.overrides.push_back(s);
                for (const std::string& s : m.overrides()) r.overrides.push_back(s);
                for (const std::string& s : o.overrides) r.overrides.push_back(s);
                r.scene = loadScene(c.scenePath, r.overrides);
                r.dir = o.outDir + "/" + c.name + "/" + res->name + "/" + m.label;
                for (char& ch : r.dir)
                    if (ch == ' ') ch = '_';
                runs.push_back(std::move(r));
            }
        plan.push_back(cr);
    }
    if (plan.empty()) throw UsageError("--resolution " + o.resolution + ": no case has such a resolution (orilla validate --list)");
    // Runs by index into `runs` (stable now that it is complete).
    size_t next = 0;
    for (CaseRuns& cr : plan)
        for (size_t i = 0; i < cr.resolutions.size() * methods.size(); ++i) cr.runs.push_back(&runs[next++]);
    fs::create_directories(o.outDir);

    std::string device;
    for (size_t i = 0; i < runs.size(); ++i) {
        Run& r = runs[i];
        if (o.reuse && finishedBefore(r)) {
            bindRunValues(r, *r.vc);
            r.reused = true;
            if (!o.quiet)
                std::fprintf(stderr, "[%zu/%zu] %s %s %s: %s before, reused\n", i + 1, runs.size(), r.vc->name.c_str(),
                             r.res->name.c_str(), r.method.label.c_str(), r.status.c_str());
            if (device.empty()) device = r.device;
            for (const Check& k : r.vc->checks) r.results.push_back(evaluate(k, r));
            continue;
        }
        RunOptions ro;
        ro.scenePath = r.vc->scenePath;
        ro.backend = o.backend;
        ro.outDir = r.dir;
        ro.overrides = r.overrides;
        ro.quiet = true;
        const double t0 = wallSeconds();
        if (!o.quiet)
            std::fprintf(stderr, "[%zu/%zu] %s %s %s ...", i + 1, runs.size(), r.vc->name.c_str(), r.res->name.c_str(),
                         r.method.label.c_str());
        {
            Runner runner(ro, r.scene);  // closed (its files flushed) before the run is evaluated
            if (device.empty()) device = deviceDescription(runner.simulation().backend());
            if (runner.run() == kInterruptedExit) {
                std::fprintf(stderr, "orilla validate: interrupted; %zu of %zu runs finished (orilla validate --reuse "
                                     "with the same options continues)\n", i, runs.size());
                return kInterruptedExit;
            }
        }
        r.wall = wallSeconds() - t0;
        bindRunValues(r, *r.vc);
        if (!o.quiet) std::fprintf(stderr, " %s, %.1f s\n", r.status.c_str(), r.wall);
        for (const Check& k : r.vc->checks) r.results.push_back(evaluate(k, r));
    }
    writeReport(o.outDir, o, plan, methods, device, wallSeconds() - wall0);
    Json info;
    info["cases"] = Json::array();
    for (const CaseRuns& cr : plan) info["cases"].push_back(cr.vc->path);
    info["methods"] = o.methods;
    info["resolution"] = o.resolution;
    info["overrides"] = o.overrides;
    info["backend"] = o.backend;
    info["device"] = device;
    info["commit"] = buildCommit();
    info["wall_seconds"] = wallSeconds() - wall0;
    writeFileAtomic(o.outDir + "/validate.json", info.dump(2) + "\n");
    if (!o.quiet) std::fprintf(stderr, "validated %zu runs in %.0f s -> %s/report.md\n", runs.size(), wallSeconds() - wall0, o.outDir.c_str());
    return 0;
}

}  // namespace orilla::app
