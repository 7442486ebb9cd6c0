#include "app/table.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "app/embedded_data.h"
#include "sim/core/error.h"

namespace orilla::app {

namespace {

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
}

}  // namespace

int Table::index(const std::string& c) const {
    for (size_t i = 0; i < columns.size(); ++i)
        if (columns[i] == c) return int(i);
    return -1;
}

std::vector<double> Table::column(const std::string& name) const {
    const int k = index(name);
    std::vector<double> v;
    if (k < 0) return v;
    v.reserve(rows.size());
    for (const auto& r : rows) v.push_back(size_t(k) < r.size() ? r[k] : NAN);
    return v;
}

Table parseTable(const std::string& text, const std::string& where) {
    Table t;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        if (t.columns.empty()) {
            t.columns = split(line);
            continue;
        }
        std::vector<double> row;
        for (const std::string& c : split(line)) {
            char* end = nullptr;
            const double v = std::strtod(c.c_str(), &end);
            row.push_back(end != c.c_str() ? v : NAN);
        }
        t.rows.push_back(std::move(row));
    }
    if (t.columns.empty()) throw Error(where + ": no header row");
    return t;
}

Table embeddedTable(const std::string& name) {
    for (const EmbeddedFile& f : embeddedData())
        if (name == f.name) return parseTable(f.text, name);
    throw Error("no reference file '" + name + "' is embedded (assets/data)");
}

bool isEmbedded(const std::string& name) {
    for (const EmbeddedFile& f : embeddedData())
        if (name == f.name) return true;
    return false;
}

double meanOver(const std::vector<double>& v, const std::vector<double>& t, double from, double to) {
    double s = 0;
    long n = 0;
    for (size_t i = 0; i < v.size() && i < t.size(); ++i)
        if (t[i] >= from && t[i] <= to && std::isfinite(v[i])) s += v[i], ++n;
    return n ? s / n : NAN;
}

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) {
    for (size_t i = 1; i < x.size() && i < y.size(); ++i)
        if (x[i - 1] <= at && at <= x[i] && x[i] > x[i - 1])
            return y[i - 1] + (y[i] - y[i - 1]) * (at - x[i - 1]) / (x[i] - x[i - 1]);
    return NAN;
}

ProfileMean readProfileMean(const std::string& path, const std::string& probe, double from) {
    ProfileMean out;
    std::ifstream in(path);
    if (!in) return out;
    std::string line;
    std::getline(in, line);  // time,profile,d_lo_dp,d_hi_dp,density_ratio,...
    std::vector<double> sum, count, centre;
    while (std::getline(in, line)) {
        const std::vector<std::string> c = split(line);
        if (c.size() < 5 || c[1] != probe || std::atof(c[0].c_str()) < from) continue;
        const double lo = std::atof(c[2].c_str()), hi = std::atof(c[3].c_str());
        const size_t bin = size_t(std::lround(lo / std::max(hi - lo, 1e-9)));
        if (bin >= sum.size()) sum.resize(bin + 1, 0.0), count.resize(bin + 1, 0.0), centre.resize(bin + 1, 0.0);
        sum[bin] += std::atof(c[4].c_str());
        count[bin] += 1;
        centre[bin] = 0.5 * (lo + hi);
    }
    for (size_t b = 0; b < sum.size(); ++b)
        if (count[b] > 0) out.d.push_back(centre[b]), out.density.push_back(sum[b] / count[b]);
    return out;
}

Table readTable(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(path + ": cannot read");
    std::stringstream ss;
    ss << in.rdbuf();
    return parseTable(ss.str(), path);
}

}  // namespace orilla::app
