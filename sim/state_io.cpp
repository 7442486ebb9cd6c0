#include "sim/state_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <tuple>

#include "sim/core/error.h"
#include "sim/core/file_io.h"

namespace orilla {

namespace {
constexpr char kMagic[8] = {'O', 'R', 'I', 'L', 'L', 'A', 'S', 'N'};
constexpr uint32_t kFormat = 1;        // the full state
constexpr uint32_t kRenderFormat = 2;  // a render snapshot (compact or half)
// Optional trailing section of format 1: the wall fields (SimState::pWall, rhoWall).
constexpr char kWallSection[4] = {'W', 'A', 'L', 'L'};
constexpr char kStepSection[4] = {'S', 'T', 'E', 'P'};  // optional: the step-rejection scale
constexpr char kNoAccelerationSection[4] = {'N', 'O', 'A', 'C'};  // optional: `a` holds no state
// Optional: the boundaries' rigid states (count, then BodyState records; docs/bodies.md).
constexpr char kBodySection[4] = {'B', 'O', 'D', 'Y'};
// Each state as 13 floats (position, orientation x y z w, velocity, angular velocity): the
// struct's padding would write whatever bytes it holds.
constexpr int kBodyFloats = 13;
void packBody(const BodyState& b, float* f) {
    const float v[kBodyFloats] = {b.position.x, b.position.y, b.position.z, b.orientation.x,
                                  b.orientation.y, b.orientation.z, b.orientation.w, b.velocity.x,
                                  b.velocity.y, b.velocity.z, b.angularVelocity.x,
                                  b.angularVelocity.y, b.angularVelocity.z};
    for (int k = 0; k < kBodyFloats; ++k) f[k] = v[k];
}
BodyState unpackBody(const float* f) {
    BodyState b;
    b.position = Vec3{f[0], f[1], f[2]};
    b.orientation = Vec4{f[3], f[4], f[5], f[6]};
    b.velocity = Vec3{f[7], f[8], f[9]};
    b.angularVelocity = Vec3{f[10], f[11], f[12]};
    return b;
}

template <class T>
void put(std::ostream& o, const T& v) {
    o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void putArray(std::ostream& o, const std::vector<T>& v) {
    o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}
template <class T>
void get(std::istream& in, T& v, const std::string& path) {
    if (!in.read(reinterpret_cast<char*>(&v), sizeof(T)))
        throw Error(path + ": truncated snapshot");
}
template <class T>
void getArray(std::istream& in, std::vector<T>& v, size_t n, const std::string& path) {
    v.resize(n);
    if (!in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T))))
        throw Error(path + ": truncated snapshot");
}
// Only a scene with moving boundaries has them (Simulation::state).
void putBodies(std::ostream& o, const SimState& s) {
    if (s.bodies.empty()) return;
    o.write(kBodySection, sizeof(kBodySection));
    put(o, static_cast<uint64_t>(s.bodies.size()));
    std::vector<float> packed(s.bodies.size() * kBodyFloats);
    for (size_t b = 0; b < s.bodies.size(); ++b) packBody(s.bodies[b], &packed[b * kBodyFloats]);
    putArray(o, packed);
}
void getBodies(std::istream& in, SimState& s, const std::string& path) {
    uint64_t count = 0;
    get(in, count, path);
    if (count > (1u << 20)) throw Error(path + ": corrupt snapshot (boundary count)");
    std::vector<float> packed;
    getArray(in, packed, count * kBodyFloats, path);
    for (size_t b = 0; b < count; ++b) s.bodies.push_back(unpackBody(&packed[b * kBodyFloats]));
}
SimState readRenderSnapshot(std::istream& in, const std::string& path);  // format 2, below
// Opens a snapshot and reads its magic and format number (the stream then stands after them).
uint32_t openSnapshot(std::ifstream& in, const std::string& path) {
    in.open(path, std::ios::binary);
    if (!in) throw Error(path + ": cannot open the snapshot");
    char magic[8];
    if (!in.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0)
        throw Error(path + ": not an orilla snapshot");
    uint32_t format = 0;
    get(in, format, path);
    return format;
}
}  // namespace

void writeSnapshot(const std::string& path, const SimState& s) {
    writeFileAtomic(path, [&](std::ostream& o) {
        o.write(kMagic, sizeof(kMagic));
        put(o, kFormat);
        put(o, static_cast<int32_t>(s.dimension));
        put(o, static_cast<uint64_t>(s.x.size()));
        put(o, static_cast<int64_t>(s.step));
        put(o, s.time);
        putArray(o, s.x);
        putArray(o, s.v);
        // No acceleration kept (output.acceleration off): zeros in its place and a section that
        // says so, so that the reader leaves it out rather than reading zeros as a state.
        putArray(o, s.a.empty() ? std::vector<Vec4>(s.x.size()) : s.a);
        putArray(o, s.p);
        putArray(o, s.id);
        if (!s.pWall.empty()) {
            o.write(kWallSection, sizeof(kWallSection));
            putArray(o, s.pWall);
            putArray(o, s.rhoWall);
        }
        if (s.dtScale != 1.f) {  // step rejection in progress: the scale the next step starts from
            o.write(kStepSection, sizeof(kStepSection));
            put(o, s.dtScale);
        }
        if (s.a.empty()) o.write(kNoAccelerationSection, sizeof(kNoAccelerationSection));
        putBodies(o, s);
    });
}

SimState readSnapshot(const std::string& path) {
    std::ifstream in;
    const uint32_t format = openSnapshot(in, path);
    if (format == kRenderFormat) return readRenderSnapshot(in, path);
    if (format != kFormat)
        throw Error(path + ": snapshot format " + std::to_string(format) + ", this build reads " +
                    std::to_string(kFormat) + " and " + std::to_string(kRenderFormat));
    SimState s;
    int32_t dim = 0;
    uint64_t n = 0;
    int64_t step = 0;
    get(in, dim, path);
    get(in, n, path);
    get(in, step, path);
    get(in, s.time, path);
    if (n > (1ull << 31)) throw Error(path + ": corrupt snapshot (particle count)");
    s.dimension = dim;
    s.step = static_cast<long>(step);
    getArray(in, s.x, n, path);
    getArray(in, s.v, n, path);
    getArray(in, s.a, n, path);
    getArray(in, s.p, n, path);
    getArray(in, s.id, n, path);
    char section[4];
    while (in.read(section, sizeof(section))) {
        if (std::memcmp(section, kWallSection, sizeof(section)) == 0) {
            getArray(in, s.pWall, n, path);
            getArray(in, s.rhoWall, n, path);
        } else if (std::memcmp(section, kStepSection, sizeof(section)) == 0) {
            get(in, s.dtScale, path);
        } else if (std::memcmp(section, kNoAccelerationSection, sizeof(section)) == 0) {
            s.a.clear();
        } else if (std::memcmp(section, kBodySection, sizeof(section)) == 0) {
            getBodies(in, s, path);
        } else {
            throw Error(path + ": corrupt snapshot (unknown section after the particle arrays)");
        }
    }
    return s;
}

// [SECTION] half floats -------------------------------------------------------------------------

uint16_t floatToHalf(float f) {
    uint32_t x;
    std::memcpy(&x, &f, sizeof(x));
    const uint32_t sign = (x >> 16) & 0x8000u;
    const uint32_t a = x & 0x7fffffffu;
    if (a >= 0x7f800000u) return static_cast<uint16_t>(sign | (a > 0x7f800000u ? 0x7e00u : 0x7c00u));
    if (a >= 0x477ff000u) return static_cast<uint16_t>(sign | 0x7c00u);  // rounds to 65536 or more
    if (a < 0x38800000u) {  // below 2^-14: a subnormal half, m 2^-24 (the product is exact)
        float v;
        std::memcpy(&v, &a, sizeof(v));
        return static_cast<uint16_t>(sign | static_cast<uint32_t>(std::nearbyint(v * 16777216.f)));
    }
    uint32_t h = ((((a >> 23) - 127 + 15) << 10) | ((a & 0x7fffffu) >> 13));
    const uint32_t rest = a & 0x1fffu;  // the 13 dropped bits: round to nearest, ties to even
    if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;  // a carry into the exponent is right
    return static_cast<uint16_t>(sign | h);
}

float halfToFloat(uint16_t h) {
    const uint32_t sign = (uint32_t(h) & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
    uint32_t x;
    if (e == 0) {
        const float v = float(m) * (1.f / 16777216.f);
        std::memcpy(&x, &v, sizeof(x));
        x |= sign;
    } else if (e == 31) {
        x = sign | 0x7f800000u | (m << 13);
    } else {
        x = sign | ((e - 15 + 127) << 23) | (m << 13);
    }
    float f;
    std::memcpy(&f, &x, sizeof(f));
    return f;
}

// [SECTION] render snapshots ------------------------------------------------------------------
//
// Format 2: magic, format, precision (1 compact, 2 half), dimension, count, step, time, flags
// (bit 0: density evaluated), spacing, rest density, pressure scale; then
//   compact: position xyz, velocity xyz (float32, 3n each), density (n, if evaluated), pressure (n);
//   half:    the block count and per block (int32 bx, by, bz, uint32 count), the particles grouped
//            by block (blocks in x-fastest order, each block's particles in state order): position
//            offsets from the block centre in spacings, velocity, rho / rho0 - 1 (if evaluated) and
//            p / scale, all binary16;
// then the optional BODY section of format 1.

namespace {

constexpr double kBlockSpacings = 4;  // half: a block's edge in spacings (offsets within +-2)

uint32_t precisionCode(SnapshotPrecision p) { return p == SnapshotPrecision::Half ? 2u : 1u; }

struct Block {
    int32_t b[3];
    uint32_t count;
};

// The binary16 nearest to v (|v| < 65504): through float, then the better of its neighbours, so
// that rounding twice (double to float to half) cannot add to the half's own 2^-11 relative.
uint16_t nearestHalf(double v) {
    const uint16_t h = floatToHalf(static_cast<float>(v));
    uint16_t best = h;
    double err = std::fabs(double(halfToFloat(h)) - v);
    for (const int step : {-1, 1}) {
        const int c = int(h & 0x7fffu) + step;
        if (c < 0 || c >= 0x7c00) continue;
        const uint16_t cand = static_cast<uint16_t>((h & 0x8000u) | uint32_t(c));
        const double e = std::fabs(double(halfToFloat(cand)) - v);
        if (e < err) best = cand, err = e;
    }
    return best;
}

}  // namespace

void writeRenderSnapshot(const std::string& path, const SimState& s, const std::vector<float>& density,
                         const RenderSnapshotInfo& info) {
    SPH_CHECK(info.precision != SnapshotPrecision::Full, "writeRenderSnapshot: compact or half");
    const size_t n = s.x.size();
    SPH_CHECK(!info.evaluated || density.size() == n, "writeRenderSnapshot: one density per particle");
    const double dp = info.spacing;
    float pmax = 0;
    for (float p : s.p) pmax = std::max(pmax, std::fabs(p));
    const float pscale = pmax > 0 && std::isfinite(pmax) ? pmax / 16384.f : 1.f;
    writeFileAtomic(path, [&](std::ostream& o) {
        o.write(kMagic, sizeof(kMagic));
        put(o, kRenderFormat);
        put(o, precisionCode(info.precision));
        put(o, static_cast<int32_t>(s.dimension));
        put(o, static_cast<uint64_t>(n));
        put(o, static_cast<int64_t>(s.step));
        put(o, s.time);
        put(o, static_cast<uint32_t>(info.evaluated ? 1 : 0));
        put(o, info.spacing);
        put(o, info.restDensity);
        put(o, pscale);
        if (info.precision == SnapshotPrecision::Compact) {
            std::vector<float> x(3 * n), v(3 * n);
            for (size_t i = 0; i < n; ++i) {
                x[3 * i] = s.x[i].x, x[3 * i + 1] = s.x[i].y, x[3 * i + 2] = s.x[i].z;
                v[3 * i] = s.v[i].x, v[3 * i + 1] = s.v[i].y, v[3 * i + 2] = s.v[i].z;
            }
            putArray(o, x);
            putArray(o, v);
            if (info.evaluated) putArray(o, density);
            putArray(o, s.p);
        } else {
            // Each particle's block (of kBlockSpacings spacings, from the origin), in double so that
            // the offset is the exact difference before its rounding to half; clamped to +-2^30
            // blocks (only a particle lost that far would be, and it is then drawn wrongly).
            const double edge = kBlockSpacings * dp;
            std::vector<std::array<int32_t, 3>> key(n);
            for (size_t i = 0; i < n; ++i) {
                const double c[3] = {s.x[i].x, s.x[i].y, s.x[i].z};
                for (int a = 0; a < 3; ++a) {
                    const double b = std::floor(c[a] / edge);
                    key[i][a] = static_cast<int32_t>(
                        std::isfinite(b) ? std::clamp(b, -1073741824.0, 1073741824.0) : 0);
                }
            }
            std::vector<uint32_t> order(n);
            std::iota(order.begin(), order.end(), 0u);
            std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
                const auto& ka = key[a];
                const auto& kb = key[b];
                return std::tie(ka[2], ka[1], ka[0]) < std::tie(kb[2], kb[1], kb[0]);
            });
            std::vector<Block> blocks;
            for (size_t r = 0; r < n; ++r) {
                const auto& k = key[order[r]];
                if (blocks.empty() || std::memcmp(blocks.back().b, k.data(), sizeof(blocks.back().b)) != 0)
                    blocks.push_back(Block{{k[0], k[1], k[2]}, 0});
                ++blocks.back().count;
            }
            std::vector<uint16_t> x(3 * n), v(3 * n), rho(info.evaluated ? n : 0), p(n);
            for (size_t r = 0; r < n; ++r) {
                const uint32_t i = order[r];
                const double c[3] = {s.x[i].x, s.x[i].y, s.x[i].z};
                for (int a = 0; a < 3; ++a) {
                    const double centre = (key[i][a] + 0.5) * edge;
                    x[3 * r + a] = nearestHalf((c[a] - centre) / dp);
                }
                v[3 * r] = floatToHalf(s.v[i].x), v[3 * r + 1] = floatToHalf(s.v[i].y);
                v[3 * r + 2] = floatToHalf(s.v[i].z);
                if (info.evaluated) rho[r] = floatToHalf(density[i] / info.restDensity - 1.f);
                p[r] = floatToHalf(s.p[i] / pscale);
            }
            put(o, static_cast<uint64_t>(blocks.size()));
            putArray(o, blocks);
            putArray(o, x);
            putArray(o, v);
            if (info.evaluated) putArray(o, rho);
            putArray(o, p);
        }
        putBodies(o, s);
    });
}

namespace {

SimState readRenderSnapshot(std::istream& in, const std::string& path) {
    SimState s;
    uint32_t code = 0, flags = 0;
    int32_t dim = 0;
    uint64_t n = 0;
    int64_t step = 0;
    float spacing = 0, rho0 = 0, pscale = 0;
    get(in, code, path);
    if (code != 1 && code != 2)
        throw Error(path + ": corrupt snapshot (precision " + std::to_string(code) + ")");
    get(in, dim, path);
    get(in, n, path);
    get(in, step, path);
    get(in, s.time, path);
    get(in, flags, path);
    get(in, spacing, path);
    get(in, rho0, path);
    get(in, pscale, path);
    if (n > (1ull << 31)) throw Error(path + ": corrupt snapshot (particle count)");
    s.precision = code == 2 ? SnapshotPrecision::Half : SnapshotPrecision::Compact;
    s.dimension = dim;
    s.step = static_cast<long>(step);
    const bool evaluated = flags & 1u;
    s.x.resize(n);
    s.v.resize(n);
    // No acceleration in a render snapshot (s.a empty): the exports leave the field out.
    s.p.resize(n);
    s.id.resize(n);
    std::iota(s.id.begin(), s.id.end(), 0u);
    if (evaluated) s.rho.resize(n);
    if (s.precision == SnapshotPrecision::Compact) {
        std::vector<float> x, v;
        getArray(in, x, 3 * n, path);
        getArray(in, v, 3 * n, path);
        if (evaluated) getArray(in, s.rho, n, path);
        getArray(in, s.p, n, path);
        for (size_t i = 0; i < n; ++i) {
            s.x[i] = Vec4{x[3 * i], x[3 * i + 1], x[3 * i + 2], 0.f};
            s.v[i] = Vec4{v[3 * i], v[3 * i + 1], v[3 * i + 2], 0.f};
        }
    } else {
        uint64_t count = 0;
        get(in, count, path);
        if (count > n) throw Error(path + ": corrupt snapshot (block count)");
        std::vector<Block> blocks;
        getArray(in, blocks, count, path);
        std::vector<uint16_t> x, v, rho, p;
        getArray(in, x, 3 * n, path);
        getArray(in, v, 3 * n, path);
        if (evaluated) getArray(in, rho, n, path);
        getArray(in, p, n, path);
        const double dp = spacing, edge = kBlockSpacings * dp;
        size_t r = 0;
        for (const Block& b : blocks) {
            if (b.count > n - r) throw Error(path + ": corrupt snapshot (block sizes)");
            for (uint32_t k = 0; k < b.count; ++k, ++r) {
                float c[3];
                for (int a = 0; a < 3; ++a)
                    c[a] = static_cast<float>((b.b[a] + 0.5) * edge + double(halfToFloat(x[3 * r + a])) * dp);
                s.x[r] = Vec4{c[0], c[1], c[2], 0.f};
            }
        }
        if (r != n) throw Error(path + ": corrupt snapshot (block sizes)");
        for (size_t i = 0; i < n; ++i) {
            s.v[i] = Vec4{halfToFloat(v[3 * i]), halfToFloat(v[3 * i + 1]), halfToFloat(v[3 * i + 2]), 0.f};
            if (evaluated) s.rho[i] = rho0 * (1.f + halfToFloat(rho[i]));
            s.p[i] = halfToFloat(p[i]) * pscale;
        }
    }
    char section[4];
    while (in.read(section, sizeof(section))) {
        if (std::memcmp(section, kBodySection, sizeof(section)) != 0)
            throw Error(path + ": corrupt snapshot (unknown section after the particle arrays)");
        getBodies(in, s, path);
    }
    return s;
}

}  // namespace

SnapshotPrecision snapshotPrecision(const std::string& path) {
    std::ifstream in;
    const uint32_t format = openSnapshot(in, path);
    uint32_t code = 0;
    if (format == kFormat) return SnapshotPrecision::Full;
    if (format != kRenderFormat) throw Error(path + ": snapshot format " + std::to_string(format));
    get(in, code, path);
    return code == 2 ? SnapshotPrecision::Half : SnapshotPrecision::Compact;
}

}  // namespace orilla
