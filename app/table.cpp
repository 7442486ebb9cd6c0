#include "app/table.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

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

Table readTable(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(path + ": cannot read");
    std::stringstream ss;
    ss << in.rdbuf();
    return parseTable(ss.str(), path);
}

}  // namespace orilla::app
