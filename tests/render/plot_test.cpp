// The CPU drawing of report plots and compare panels (render/canvas.h, render/plot.h): round
// ticks, text that leaves ink where it is drawn and nowhere else, and plots that draw each series
// in its colour and are the same pixels for the same input.
#include <gtest/gtest.h>

#include <cmath>

#include "render/canvas.h"
#include "render/plot.h"

using namespace orilla::render;

namespace {

long countColor(const Image& img, Rgb c) {
    long n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.pixel(x, y);
            n += p[0] == c.r && p[1] == c.g && p[2] == c.b;
        }
    return n;
}

TEST(Plot, TicksAreRoundAndCoverTheRange) {
    const std::vector<double> t = niceTicks(0.013, 0.871, 6);
    ASSERT_GE(t.size(), 4u);
    EXPECT_NEAR(t.front(), 0.2, 1e-12);  // steps of 0.2 for a range of ~0.86
    for (size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], 0.2, 1e-12);
    EXPECT_LE(t.back(), 0.871);
    EXPECT_EQ(niceTicks(-5, 5, 5), (std::vector<double>{-4, -2, 0, 2, 4}));
    EXPECT_TRUE(niceTicks(1, 1).empty());
}

TEST(Canvas, TextInksOnlyItsBox) {
    Image img = blankImage(200, 40, Rgb{255, 255, 255});
    drawText(img, "orilla 0.5", 10, 10, 2, Rgb{0, 0, 0});
    const int w = textWidth("orilla 0.5", 2);
    EXPECT_GT(w, 40);
    long inside = 0, outside = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const bool ink = img.pixel(x, y)[0] == 0;
            const bool in = x >= 10 && x < 10 + w && y >= 10 && y < 10 + 20;
            (in ? inside : outside) += ink;
        }
    EXPECT_GT(inside, 50);
    EXPECT_EQ(outside, 0);
}

TEST(Plot, DrawsEverySeriesInItsColourDeterministically) {
    PlotSpec p;
    p.title = "test";
    p.xLabel = "x";
    p.yLabel = "y";
    std::vector<double> x, a, b;
    for (int i = 0; i <= 50; ++i) x.push_back(i * 0.1), a.push_back(std::sin(i * 0.1)), b.push_back(0.5 * std::cos(i * 0.1));
    p.series.push_back({"sin", x, a, seriesColor(0)});
    p.series.push_back({"cos", x, b, seriesColor(1)});
    const Image img = plot(p);
    EXPECT_EQ(img.width, 900);
    EXPECT_EQ(img.height, 540);
    EXPECT_GT(countColor(img, seriesColor(0)), 300);
    EXPECT_GT(countColor(img, seriesColor(1)), 300);
    EXPECT_EQ(plot(p).rgba, img.rgba);
}

}  // namespace
