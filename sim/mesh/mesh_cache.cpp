#include "sim/mesh/mesh_cache.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace orilla::mesh {

namespace fs = std::filesystem;

namespace {
std::atomic<bool> g_enabled{true};
constexpr char kMagic[8] = {'O', 'R', 'S', 'M', 'P', 'L', '0', '1'};
}  // namespace

void setCacheEnabled(bool enabled) { g_enabled = enabled; }
bool cacheEnabled() { return g_enabled; }

std::string cacheDirectory() {
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/orilla";
    if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/orilla";
    return "";
}

uint64_t sampleKey(const LoadedMesh& m, const SampleOptions& o, bool twoSided) {
    uint64_t h = fnv1a(&m.contentHash, sizeof(m.contentHash));
    const MeshTransform& t = m.transform;
    const float f[] = {t.scale.x, t.scale.y, t.scale.z, t.rotation.x, t.rotation.y, t.rotation.z,
                       t.translation.x, t.translation.y, t.translation.z, o.spacing, o.offset,
                       o.featureAngleDeg};
    h = fnv1a(f, sizeof(f), h);
    const int i[] = {kSamplerVersion, o.obstacle ? 1 : 0, twoSided ? 1 : 0};
    return fnv1a(i, sizeof(i), h);
}

SurfaceSamples cachedSamples(uint64_t key, const std::function<SurfaceSamples()>& compute) {
    const std::string dir = cacheDirectory();
    if (!cacheEnabled() || dir.empty()) return compute();
    char name[32];
    std::snprintf(name, sizeof(name), "%016llx.bin", static_cast<unsigned long long>(key));
    const fs::path path = fs::path(dir) / "samples" / name;
    {
        std::ifstream in(path, std::ios::binary);
        char magic[8];
        uint64_t n = 0, counts[4] = {};
        int groups = 0;
        if (in.read(magic, 8) && std::equal(magic, magic + 8, kMagic) &&
            in.read(reinterpret_cast<char*>(&n), sizeof(n)) &&
            in.read(reinterpret_cast<char*>(&groups), sizeof(groups)) &&
            in.read(reinterpret_cast<char*>(counts), sizeof(counts)) && n > 0 && n < (1ull << 32)) {
            SurfaceSamples s;
            s.position.resize(n);
            s.surface.resize(n);
            s.groups = groups;
            s.corners = counts[0], s.edgeSamples = counts[1], s.faceSamples = counts[2],
            s.thinned = counts[3];
            if (in.read(reinterpret_cast<char*>(s.position.data()), n * sizeof(Vec3)) &&
                in.read(reinterpret_cast<char*>(s.surface.data()), n * sizeof(int)))
                return s;
        }
    }
    SurfaceSamples s = compute();
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    const fs::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary);
        const uint64_t n = s.position.size();
        const uint64_t counts[4] = {s.corners, s.edgeSamples, s.faceSamples, s.thinned};
        out.write(kMagic, 8);
        out.write(reinterpret_cast<const char*>(&n), sizeof(n));
        out.write(reinterpret_cast<const char*>(&s.groups), sizeof(s.groups));
        out.write(reinterpret_cast<const char*>(counts), sizeof(counts));
        out.write(reinterpret_cast<const char*>(s.position.data()), n * sizeof(Vec3));
        out.write(reinterpret_cast<const char*>(s.surface.data()), n * sizeof(int));
        if (!out) {
            out.close();
            fs::remove(tmp, ec);
            return s;  // a cache that cannot be written is not an error
        }
    }
    fs::rename(tmp, path, ec);
    if (ec) fs::remove(tmp, ec);
    return s;
}

}  // namespace orilla::mesh
