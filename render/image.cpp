#include "render/image.h"

#include <algorithm>
#include <cstdlib>

#include "sim/core/error.h"
#include "sim/core/file_io.h"

// The implementations come compiled from Debian's libstb (linked statically).
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

namespace orilla::render {

void writePng(const std::string& path, const Image& image) {
    // Encoding dominates a frame on the CPU machine. zlib level 4 and the Sub filter on every row
    // (instead of level 8 and trying all five filters per row): ~40 % less time on a 1080p frame
    // of the dam break (200 -> 118 ms), and a 3 % smaller file. stb's settings are globals: set
    // once (a thread-safe static), not by every encoder thread.
    static const bool configured = [] {
        stbi_write_png_compression_level = 4;
        stbi_write_force_png_filter = 1;
        return true;
    }();
    (void)configured;
    std::string bytes;
    auto sink = [](void* ctx, void* data, int size) {
        static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), size);
    };
    if (!stbi_write_png_to_func(sink, &bytes, image.width, image.height, 4, image.rgba.data(),
                                image.width * 4))
        throw Error(path + ": cannot encode the PNG");
    writeFileAtomic(path, bytes);
}

Image readPng(const std::string& path) {
    int w = 0, h = 0, channels = 0;
    unsigned char* data = stbi_load(path.c_str(), &w, &h, &channels, 4);
    if (!data) throw Error(path + ": cannot read the PNG (" + stbi_failure_reason() + ")");
    Image img;
    img.width = w;
    img.height = h;
    img.rgba.assign(data, data + size_t(w) * h * 4);
    stbi_image_free(data);
    return img;
}

Image downsample(Image image, int factor) {
    if (factor <= 1) return image;
    Image out;
    out.width = image.width / factor;
    out.height = image.height / factor;
    out.rgba.resize(size_t(out.width) * out.height * 4);
    const int n = factor * factor;
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 4; ++c) {
                int sum = 0;
                for (int j = 0; j < factor; ++j)
                    for (int i = 0; i < factor; ++i)
                        sum += image.pixel(x * factor + i, y * factor + j)[c];
                out.pixel(x, y)[c] = uint8_t((sum + n / 2) / n);
            }
    return out;
}

Comparison compareImages(const Image& actual, const Image& expected, const Tolerance& tol) {
    Comparison c;
    if (actual.width != expected.width || actual.height != expected.height) {
        c.sizeMatches = false;
        return c;
    }
    c.diff.width = actual.width;
    c.diff.height = actual.height;
    c.diff.rgba.assign(actual.rgba.size(), 255);
    for (int y = 0; y < actual.height; ++y)
        for (int x = 0; x < actual.width; ++x) {
            const uint8_t* a = actual.pixel(x, y);
            const uint8_t* e = expected.pixel(x, y);
            int d = 0;
            for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a[k]) - int(e[k])));
            c.maxChannelDiff = std::max(c.maxChannelDiff, d);
            uint8_t* out = c.diff.pixel(x, y);
            if (d > tol.channel) {
                ++c.badPixels;
                out[0] = 255, out[1] = 0, out[2] = 0;
            } else {
                // Small differences as grey levels (x4), so that drift is visible before it fails.
                const uint8_t g = uint8_t(std::min(255, d * 4));
                out[0] = out[1] = out[2] = g;
            }
        }
    c.badFraction = double(c.badPixels) / std::max(1, actual.width * actual.height);
    c.passed = c.badFraction <= tol.fraction;
    return c;
}

}  // namespace orilla::render
