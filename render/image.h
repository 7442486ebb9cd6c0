// RGBA8 images (rows top to bottom), PNG files through stb (written atomically: a temporary file
// renamed into place, so a crash never leaves a half-written frame) and image comparison for
// visual regression (Filament's renderdiff idea: a per-channel tolerance AND a bad-pixel fraction).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace orilla::render {

struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;  // width * height * 4
    const uint8_t* pixel(int x, int y) const { return &rgba[(size_t(y) * width + x) * 4]; }
    uint8_t* pixel(int x, int y) { return &rgba[(size_t(y) * width + x) * 4]; }
};

void writePng(const std::string& path, const Image& image);  // throws Error
Image readPng(const std::string& path);                       // throws Error naming the file

// Box filter by an integer factor (supersampling: render at factor x the size, then this).
Image downsample(Image image, int factor);  // factor 1: the image itself, moved

struct Tolerance {
    int channel = 24;          // a pixel differs when a channel differs by more than this (0..255)
    double fraction = 0.005;   // the images differ when more than this fraction of pixels differ
};

struct Comparison {
    bool sizeMatches = true;
    long badPixels = 0;
    double badFraction = 0;
    int maxChannelDiff = 0;
    bool passed = false;
    Image diff;  // |actual - expected| amplified, bad pixels in red
};
Comparison compareImages(const Image& actual, const Image& expected, const Tolerance& tol);

}  // namespace orilla::render
