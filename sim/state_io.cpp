#include "sim/state_io.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sim/core/error.h"

namespace orilla {

namespace {
constexpr char kMagic[8] = {'O', 'R', 'I', 'L', 'L', 'A', 'S', 'N'};
constexpr uint32_t kFormat = 1;
// Optional trailing section of format 1: the wall fields (SimState::pWall, rhoWall).
constexpr char kWallSection[4] = {'W', 'A', 'L', 'L'};
constexpr char kStepSection[4] = {'S', 'T', 'E', 'P'};  // optional: the step-rejection scale
constexpr char kCflSection[4] = {'C', 'F', 'L', 'S'};   // optional: time.target_iterations' scale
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
}  // namespace

void writeSnapshot(const std::string& path, const SimState& s) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
        if (!o) throw Error(path + ": cannot write the snapshot");
        o.write(kMagic, sizeof(kMagic));
        put(o, kFormat);
        put(o, static_cast<int32_t>(s.dimension));
        put(o, static_cast<uint64_t>(s.x.size()));
        put(o, static_cast<int64_t>(s.step));
        put(o, s.time);
        putArray(o, s.x);
        putArray(o, s.v);
        putArray(o, s.a);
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
        if (s.cflScale != 1.f) {
            o.write(kCflSection, sizeof(kCflSection));
            put(o, s.cflScale);
        }
        // Only a scene with moving boundaries has them (Simulation::state).
        if (!s.bodies.empty()) {
            o.write(kBodySection, sizeof(kBodySection));
            put(o, static_cast<uint64_t>(s.bodies.size()));
            std::vector<float> packed(s.bodies.size() * kBodyFloats);
            for (size_t b = 0; b < s.bodies.size(); ++b) packBody(s.bodies[b], &packed[b * kBodyFloats]);
            putArray(o, packed);
        }
        if (!o.flush()) throw Error(path + ": snapshot write failed");
    }
    std::filesystem::rename(tmp, path);
}

SimState readSnapshot(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path + ": cannot open the snapshot");
    char magic[8];
    if (!in.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0)
        throw Error(path + ": not an orilla snapshot");
    uint32_t format = 0;
    get(in, format, path);
    if (format != kFormat)
        throw Error(path + ": snapshot format " + std::to_string(format) + ", this build reads " +
                    std::to_string(kFormat));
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
        } else if (std::memcmp(section, kCflSection, sizeof(section)) == 0) {
            get(in, s.cflScale, path);
        } else if (std::memcmp(section, kBodySection, sizeof(section)) == 0) {
            uint64_t count = 0;
            get(in, count, path);
            if (count > (1u << 20)) throw Error(path + ": corrupt snapshot (boundary count)");
            std::vector<float> packed;
            getArray(in, packed, count * kBodyFloats, path);
            for (size_t b = 0; b < count; ++b) s.bodies.push_back(unpackBody(&packed[b * kBodyFloats]));
        } else {
            throw Error(path + ": corrupt snapshot (unknown section after the particle arrays)");
        }
    }
    return s;
}

}  // namespace orilla
