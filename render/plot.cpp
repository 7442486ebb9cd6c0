#include "render/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace orilla::render {

Rgb seriesColor(int i) {
    static const Rgb kColors[8] = {{0, 114, 178}, {213, 94, 0}, {0, 158, 115}, {204, 121, 167},
                                   {230, 159, 0}, {86, 180, 233}, {0, 0, 0}, {240, 228, 66}};
    return kColors[((i % 8) + 8) % 8];
}

std::vector<double> niceTicks(double lo, double hi, int target) {
    std::vector<double> ticks;
    if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return ticks;
    const double raw = (hi - lo) / std::max(1, target);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step)
        ticks.push_back(std::fabs(t) < 1e-12 * step ? 0.0 : t);
    return ticks;
}

namespace {

std::string tickLabel(double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.4g", v);
    return buf;
}

}  // namespace

Image plot(const PlotSpec& spec) {
    const int W = spec.width, H = spec.height;
    const int scale = std::max(1, int(std::lround(H / 300.0)));
    Image img = blankImage(W, H, Rgb{255, 255, 255});
    const Rgb ink{30, 30, 30}, grid{225, 225, 225};

    // Data range, padded 5 %.
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (const PlotSeries& s : spec.series)
        for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
            if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
            x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
            y0 = std::min(y0, s.y[i]), y1 = std::max(y1, s.y[i]);
        }
    if (spec.yReference) y0 = std::min(y0, *spec.yReference), y1 = std::max(y1, *spec.yReference);
    if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (!(x1 > x0)) x0 -= 0.5, x1 += 0.5;
    if (!(y1 > y0)) y0 -= 0.5 * std::max(1.0, std::fabs(y0)), y1 += 0.5 * std::max(1.0, std::fabs(y1));
    const double px = 0.03 * (x1 - x0), py = 0.06 * (y1 - y0);
    x0 = spec.xMin.value_or(x0 - px), x1 = spec.xMax.value_or(x1 + px);
    y0 = spec.yMin.value_or(y0 - py), y1 = spec.yMax.value_or(y1 + py);

    // Plot area.
    const int left = 16 * scale + 9 * 5 * scale, right = W - 12 * scale;
    const int top = 22 * scale, bottom = H - 26 * scale;
    auto X = [&](double v) { return float(left + (v - x0) / (x1 - x0) * (right - left)); };
    auto Y = [&](double v) { return float(bottom - (v - y0) / (y1 - y0) * (bottom - top)); };

    for (double t : niceTicks(x0, x1)) {
        const float x = X(t);
        drawLine(img, x, float(top), x, float(bottom), grid, 1);
        const std::string l = tickLabel(t);
        drawText(img, l, int(x) - textWidth(l, scale) / 2, bottom + 4 * scale, scale, ink);
    }
    for (double t : niceTicks(y0, y1)) {
        const float y = Y(t);
        drawLine(img, float(left), y, float(right), y, grid, 1);
        const std::string l = tickLabel(t);
        drawText(img, l, left - 4 * scale - textWidth(l, scale), int(y) - 3 * scale, scale, ink);
    }
    if (spec.yReference && *spec.yReference >= y0 && *spec.yReference <= y1)
        drawLine(img, float(left), Y(*spec.yReference), float(right), Y(*spec.yReference),
                 Rgb{120, 120, 120}, std::max(1, scale / 2), 6.f * scale);
    strokeRect(img, left, top, right + 1, bottom + 1, ink, 1);

    // Series, clipped to the plot area by skipping points outside it.
    const int thick = std::max(1, scale);
    for (const PlotSeries& s : spec.series) {
        bool have = false;
        float lx = 0, ly = 0;
        for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
            const bool ok = std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && s.x[i] >= x0 &&
                            s.x[i] <= x1 && s.y[i] >= y0 && s.y[i] <= y1;
            if (!ok) {
                have = false;
                continue;
            }
            const float x = X(s.x[i]), y = Y(s.y[i]);
            if (s.line && have)
                drawLine(img, lx, ly, x, y, s.color, thick * std::max(1, s.weight), s.dashed ? 5.f * scale : 0.f);
            if (s.markers)
                strokeRect(img, int(x) - 3 * scale, int(y) - 3 * scale, int(x) + 3 * scale + 1,
                           int(y) + 3 * scale + 1, s.color, thick);
            lx = x, ly = y, have = true;
        }
    }

    // Title, axis labels, legend (top right inside the area).
    drawText(img, spec.title, left, 2 * scale, scale, ink);
    drawText(img, spec.xLabel, (left + right) / 2 - textWidth(spec.xLabel, scale) / 2,
             bottom + 15 * scale, scale, ink);
    drawText(img, spec.yLabel, 4 * scale, top - 10 * scale, scale, ink);  // below the title
    int widest = 0;
    for (const PlotSeries& s : spec.series) widest = std::max(widest, textWidth(s.label, scale));
    // The legend goes in the corner of the plot area that covers the fewest data points.
    // Series without a label (a second band line, say) stay out of the legend.
    int entries = 0;
    for (const PlotSeries& s : spec.series) entries += !s.label.empty();
    const int legendW = widest + 30 * scale, legendH = entries * 10 * scale + 4 * scale;
    int lx = right - legendW + 4 * scale, ly = top + 6 * scale;
    long fewest = -1;
    for (int corner = 0; corner < 4; ++corner) {
        const int cx = corner % 2 ? left + 8 * scale : right - legendW + 4 * scale;
        const int cy = corner < 2 ? top + 6 * scale : bottom - legendH - 4 * scale;
        long covered = 0;
        for (const PlotSeries& s : spec.series)
            for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
                if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
                const float x = X(s.x[i]), y = Y(s.y[i]);
                covered += x >= cx - 4 * scale && x <= cx + legendW && y >= cy - 3 * scale && y <= cy + legendH;
            }
        if (fewest < 0 || covered < fewest) fewest = covered, lx = cx, ly = cy;
    }
    if (entries > 0) {
        fillRect(img, lx - 4 * scale, ly - 3 * scale, lx + legendW - 8 * scale,
                 ly + entries * 10 * scale + 1 * scale, Rgb{255, 255, 255}, 0.85f);
        for (const PlotSeries& s : spec.series) {
            if (s.label.empty()) continue;
            if (s.line) drawLine(img, float(lx), float(ly + 3 * scale), float(lx + 16 * scale),
                                 float(ly + 3 * scale), s.color, thick * std::max(1, s.weight),
                                 s.dashed ? 4.f * scale : 0.f);
            if (s.markers)
                strokeRect(img, lx + 5 * scale, ly, lx + 11 * scale + 1, ly + 6 * scale + 1, s.color, thick);
            drawText(img, s.label, lx + 20 * scale, ly, scale, ink);
            ly += 10 * scale;
        }
    }
    return img;
}

}  // namespace orilla::render
