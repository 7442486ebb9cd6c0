// `orilla validate [CASE...]`: runs validation cases — ordinary scenes with probes, and a case file
// naming the reference data, the dimensionless mapping and the pass bands — for every boundary
// method at the resolutions asked for, and writes report.md with plots (simulation against data,
// one curve per method and resolution), summary.csv and the CSVs behind each plot
// (docs/validation.md, "Cases").
#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "app/expression.h"
#include "sim/scene.h"

namespace orilla::app {

// [SECTION] a case file (assets/scenes/validation/*.case.json) ----------------------------------

// A pass band of a `series` check, in the check's dimensionless x and y.
struct Band {
    // relative: y_sim / y_ref - 1 at every reference point with from <= x <= to;
    // absolute: y_sim - y_ref at those points;
    // slope:    the mean slope of y_sim over [from, to] against the reference's, minus 1;
    // mean:     the mean of y_sim over [from, to] against the reference's, minus 1;
    // arrival:  x_sim - x_ref, where y first reaches `level`.
    std::string type;
    double from = 0, to = 0, lower = 0, upper = 0, level = 0;
};

struct Reference {
    std::string file;  // a file of assets/data (embedded) or a path relative to the case file
    std::string x, y;  // its columns, already dimensionless
    std::string label;
};

struct Check {
    std::string name, kind, title;  // kind: series | hydrostatic | profile | value
    double windowFrom = 0, windowTo = 1e300;  // [s] of simulated time the averages cover
    // series: a probe's time series mapped to x, y and compared with a reference.
    std::string probe, column;  // column: the probe's value in its CSV (series and value checks)
    Expression x, y;
    std::string xLabel, yLabel;
    std::vector<Reference> references;  // the first carries the bands; the others are drawn
    std::vector<Band> bands;
    double smooth = 0;  // centred moving average of the simulated y over this width of x (0: none)
    double yMin = NAN, yMax = NAN;  // the plot's y range (NaN: the data's)
    // hydrostatic: time-averaged (p - rho0 g (h - z)) / (rho0 g H) of every probe of probeType,
    // h the free surface of heightProbe, H = h - floor; probes from aboveFloor to belowSurface
    // spacings are held to +-band, the others reported.
    ProbeType probeType = ProbeType::Pressure;
    std::string heightProbe;
    double floor = 0, aboveFloor = 1, belowSurface = 3, band = 0;
    // profile: a wall_profile probe's counts within k spacings (k = 1..6) within +-band of 1 and
    // its layer spacing within [spacingLower, spacingUpper].
    double spacingLower = 0, spacingUpper = 0;
    // value: a metrics.csv column (source "metrics") or a probe's series, mapped by `value`,
    // reduced over the window (mean | max | min | last) and held to [lower, upper].
    std::string source, reduce = "mean";
    Expression value;
    double lower = 0, upper = 0;
};

struct Resolution {
    std::string name, level;        // level: coarse | fine
    std::vector<std::string> set;   // --set overrides (e.g. fluid.spacing=0.002)
};

struct ValidationCase {
    std::string name, title, description;
    std::string path, scenePath;        // the case file; its scene (absolute)
    std::vector<std::string> set;       // overrides for every resolution
    std::map<std::string, double> constants;
    std::vector<Resolution> resolutions;
    std::vector<Check> checks;
};

// Throws Error naming the file and the field.
ValidationCase loadValidationCase(const std::string& path);
// The names the expressions of a check may use: t, the probe's column and v, g, rho0, dp, c0,
// M (the fluid's mass, per unit depth in 2-D), N (fluid particles) and the case's constants.
std::vector<std::string> expressionNames(const ValidationCase& c, const std::string& column);

// [SECTION] the command ---------------------------------------------------------------------------

struct ValidateOptions {
    std::vector<std::string> cases;    // names in caseDir or case-file paths; empty = all
    std::vector<std::string> methods;  // METHOD or METHOD:READING
    std::string backend = "auto";
    std::string resolution = "coarse";  // coarse | fine | all | resolution names, comma-separated
    std::string outDir = "out/validate";
    std::string caseDir;                // default: assets/scenes/validation (docs/validation.md)
    std::vector<std::string> overrides; // --set, for every run
    bool quiet = false;
    bool list = false;                  // print the cases and their resolutions, run nothing
    // Runs whose folder already holds a finished run (completed or diverged) with the same
    // effective parameters (params.json) are evaluated, not run again: a killed validation
    // resumes, a changed band or check is re-evaluated in seconds, runs made elsewhere (a GPU
    // node) join the report.
    bool reuse = false;
};

std::vector<std::string> defaultValidateMethods();
ValidateOptions parseValidateOptions(int argc, char** argv);  // throws Error naming the flag
// Exit codes: 0 every run produced its outputs and the report is written (failed bands and
// diverged runs are results, reported), 1 bad input or an error.
int validateCommand(const ValidateOptions& options);

}  // namespace orilla::app
