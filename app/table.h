// A numeric CSV as written by `orilla run` (metrics.csv, probes/*.csv, profiles.csv): a header
// row, then numbers; lines starting with '#' are comments (the reference data's provenance).
// Non-numeric cells read as NaN. Used by the commands that summarise run folders.
#pragma once

#include <string>
#include <vector>

namespace orilla::app {

struct Table {
    std::vector<std::string> columns;
    std::vector<std::vector<double>> rows;

    int index(const std::string& column) const;  // -1 when absent
    bool has(const std::string& column) const { return index(column) >= 0; }
    std::vector<double> column(const std::string& name) const;  // empty when absent
};

// Throws Error naming the file when it cannot be read.
Table readTable(const std::string& path);
Table parseTable(const std::string& text, const std::string& where);

}  // namespace orilla::app
