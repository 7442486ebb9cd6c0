// A numeric CSV as written by `orilla run` (metrics.csv, probes/*.csv, profiles.csv): a header
// row, then numbers; lines starting with '#' are comments (the reference data's provenance).
// Non-numeric cells read as NaN. Used by the commands that summarise run folders.
#pragma once

#include <cmath>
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
// A file of assets/data/ embedded in the binary (app/embedded_data.h); throws Error when absent.
Table embeddedTable(const std::string& name);
bool isEmbedded(const std::string& name);

// Series helpers. The mean of v over the samples with from <= t <= to (NaN values skipped; NaN
// when none); linear interpolation of y(x) at `at` for x ascending (NaN outside the range).
double meanOver(const std::vector<double>& v, const std::vector<double>& t, double from,
                double to = INFINITY);
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at);

// A wall_profile probe's number density n(d)/n0 from a run's profiles.csv (its rows name the
// probe in a text column), averaged over the rows with time >= from: bin centres d [spacings]
// and the means. Empty when the file or the probe is absent.
struct ProfileMean {
    std::vector<double> d, density;
};
ProfileMean readProfileMean(const std::string& path, const std::string& probe, double from);

}  // namespace orilla::app
