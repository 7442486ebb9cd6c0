// Line plots as PNG-ready images, drawn on the CPU (render/canvas.h): axes with round ticks,
// labels, a legend, lines and markers. Enough for the report plots of `orilla compare` and
// `orilla validate` without a plotting stack at run time: the same input gives the same pixels.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "render/canvas.h"

namespace orilla::render {

struct PlotSeries {
    std::string label;
    std::vector<double> x, y;  // NaN y values break the line
    Rgb color;
    bool line = true;
    bool markers = false;
    bool dashed = false;
    int weight = 1;  // line thickness in units of the plot's base thickness
};

struct PlotSpec {
    std::string title, xLabel, yLabel;
    std::vector<PlotSeries> series;
    int width = 900, height = 540;
    std::optional<double> xMin, xMax, yMin, yMax;  // default: the data's range, padded
    std::optional<double> yReference;              // a horizontal reference line (e.g. 0 or 1)
};

Image plot(const PlotSpec& spec);

// Distinguishable colours for up to 8 series (Okabe-Ito).
Rgb seriesColor(int index);

// Round tick values covering [lo, hi] (steps of 1, 2 or 5 x 10^k, about `target` of them).
std::vector<double> niceTicks(double lo, double hi, int target = 6);

}  // namespace orilla::render
