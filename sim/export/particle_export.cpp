#include "sim/export/particle_export.h"

#include <bit>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "sim/core/error.h"
#include "sim/core/file_io.h"
#include "sim/core/memory.h"
#include "sim/simulation.h"

namespace orilla {

// The arrays are written as they lie in memory: VTU says LittleEndian and PLY
// binary_little_endian, and Points is an array of packed Vec3.
static_assert(std::endian::native == std::endian::little, "particle exports assume a little-endian host");
static_assert(sizeof(Vec3) == 3 * sizeof(float), "Vec3 must be three packed floats");

ParticleFrame fluidFrame(Simulation& sim) {
    const SimState s = sim.state();  // the snapshot's download of the state
    const std::vector<float> rho = sim.density();
    std::vector<uint32_t> flags;
    const FluidView view = sim.fluidView();
    if (view.wallFlags) {
        flags.resize(static_cast<size_t>(view.n));
        memory::copyToHost(sim.backend(), flags.data(), view.wallFlags, flags.size() * sizeof(uint32_t));
    }
    const size_t n = s.x.size();
    ParticleFrame f;
    f.time = s.time;
    f.step = s.step;
    f.position.resize(n);
    f.velocity.resize(n);
    if (!s.a.empty()) f.acceleration.resize(n);  // none kept: the field is left out
    f.density.resize(n);
    f.pressure.resize(n);
    f.id.resize(n);
    if (!flags.empty()) f.wallFlags.resize(n);
    if (!s.pWall.empty()) {
        f.wallPressure.resize(n);
        f.wallDensity.resize(n);
    }
    // The arrays are cell-sorted; ids are a permutation of 0..n-1, so id order is a scatter.
    std::vector<char> seen(n, 0);
    for (size_t i = 0; i < n; ++i) {
        const uint32_t k = s.id[i];
        SPH_CHECK(k < n && !seen[k], "fluid ids are not a permutation of 0..n-1");
        seen[k] = 1;
        f.position[k] = xyz(s.x[i]);
        f.velocity[k] = xyz(s.v[i]);
        if (!s.a.empty()) f.acceleration[k] = xyz(s.a[i]);
        f.density[k] = rho[i];
        f.pressure[k] = s.p[i];
        f.id[k] = k;
        if (!flags.empty()) f.wallFlags[k] = flags[i];
        if (!s.pWall.empty()) {
            f.wallPressure[k] = s.pWall[i];
            f.wallDensity[k] = s.rhoWall[i];
        }
    }
    return f;
}

ParticleFrame boundaryFrame(const Simulation& sim) {
    const BoundaryView bv = sim.boundaryView();
    const size_t n = static_cast<size_t>(bv.n);
    std::vector<Vec4> x(n);
    ParticleFrame f;
    f.time = sim.time();
    f.step = sim.stepIndex();
    f.boundaryId.resize(n);
    if (n) {
        memory::copyToHost(sim.backend(), x.data(), bv.x, n * sizeof(Vec4));
        memory::copyToHost(sim.backend(), f.boundaryId.data(), bv.boundaryId, n * sizeof(int32_t));
    }
    // One surface per boundary, on the host, with the boundary's rigid motion (v + omega x r).
    const std::vector<Surface> surfaces = sim.hostSurfaces();
    f.position.resize(n);
    f.velocity.resize(n);
    for (size_t i = 0; i < n; ++i) {
        f.position[i] = xyz(x[i]);
        f.velocity[i] = surfaces.at(static_cast<size_t>(f.boundaryId[i])).velocityAt(xyz(x[i]));
    }
    return f;
}

// [SECTION] VTU --------------------------------------------------------------------------------

namespace {

template <class T>
void appendBytes(std::string& out, const T* data, size_t count) {
    out.append(reinterpret_cast<const char*>(data), count * sizeof(T));
}

// The DataArray elements and the appended section they point into, built together so that the
// offsets agree with the bytes.
class AppendedArrays {
public:
    template <class T>
    void add(std::string& xml, const char* indent, const char* type, const char* name, int components,
             const std::vector<T>& values) {
        const uint64_t bytes = values.size() * sizeof(T);
        char line[256];
        std::snprintf(line, sizeof(line),
                      "%s<DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"appended\" "
                      "offset=\"%zu\"/>\n",
                      indent, type, name, components, m_data.size());
        xml += line;
        appendBytes(m_data, &bytes, 1);
        appendBytes(m_data, values.data(), values.size());
    }
    const std::string& data() const { return m_data; }

private:
    std::string m_data;
};

}  // namespace

void writeVtu(const std::string& path, const ParticleFrame& f) {
    const size_t n = f.size();
    std::string xml;
    char line[256];
    xml += "<?xml version=\"1.0\"?>\n"
           "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
           "header_type=\"UInt64\">\n"
           "  <UnstructuredGrid>\n"
           "    <FieldData>\n";
    std::snprintf(line, sizeof(line),
                  "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
                  "format=\"ascii\">%.17g</DataArray>\n"
                  "      <DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" "
                  "format=\"ascii\">%ld</DataArray>\n",
                  f.time, f.step);
    xml += line;
    xml += "    </FieldData>\n";
    std::snprintf(line, sizeof(line), "    <Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n", n, n);
    xml += line;

    AppendedArrays arrays;
    const char* in = "        ";
    xml += f.density.empty() ? "      <PointData Vectors=\"velocity\">\n"
                             : "      <PointData Scalars=\"density\" Vectors=\"velocity\">\n";
    arrays.add(xml, in, "Float32", "velocity", 3, f.velocity);
    if (!f.acceleration.empty()) arrays.add(xml, in, "Float32", "acceleration", 3, f.acceleration);
    if (!f.density.empty()) arrays.add(xml, in, "Float32", "density", 1, f.density);
    if (!f.pressure.empty()) arrays.add(xml, in, "Float32", "pressure", 1, f.pressure);
    if (!f.id.empty()) arrays.add(xml, in, "UInt32", "id", 1, f.id);
    if (!f.wallFlags.empty()) arrays.add(xml, in, "UInt32", "wall_flags", 1, f.wallFlags);
    if (!f.wallPressure.empty()) arrays.add(xml, in, "Float32", "wall_pressure", 1, f.wallPressure);
    if (!f.wallDensity.empty()) arrays.add(xml, in, "Float32", "wall_density", 1, f.wallDensity);
    if (!f.boundaryId.empty()) arrays.add(xml, in, "Int32", "boundary_id", 1, f.boundaryId);
    xml += "      </PointData>\n      <Points>\n";
    arrays.add(xml, in, "Float32", "Points", 3, f.position);
    xml += "      </Points>\n      <Cells>\n";
    // One VTK_VERTEX (type 1) per particle: ParaView draws and filters points only through cells.
    std::vector<int64_t> connectivity(n), offsets(n);
    for (size_t i = 0; i < n; ++i) {
        connectivity[i] = static_cast<int64_t>(i);
        offsets[i] = static_cast<int64_t>(i + 1);
    }
    arrays.add(xml, in, "Int64", "connectivity", 1, connectivity);
    arrays.add(xml, in, "Int64", "offsets", 1, offsets);
    arrays.add(xml, in, "UInt8", "types", 1, std::vector<uint8_t>(n, 1));
    xml += "      </Cells>\n"
           "    </Piece>\n"
           "  </UnstructuredGrid>\n"
           "  <AppendedData encoding=\"raw\">\n"
           "   _";
    xml += arrays.data();
    xml += "\n  </AppendedData>\n</VTKFile>\n";
    writeFileAtomic(path, xml);
}

// [SECTION] PLY --------------------------------------------------------------------------------

void writePly(const std::string& path, const ParticleFrame& f) {
    const size_t n = f.size();
    // Columns of 4-byte values: (PLY type, name, first value, stride in bytes).
    struct Column {
        const char* type;
        const char* name;
        const char* base;
        size_t stride;
    };
    std::vector<Column> columns;
    auto vec3 = [&](const std::vector<Vec3>& v, const char* nx, const char* ny, const char* nz) {
        const char* b = reinterpret_cast<const char*>(v.data());
        columns.push_back({"float", nx, b, sizeof(Vec3)});
        columns.push_back({"float", ny, b + sizeof(float), sizeof(Vec3)});
        columns.push_back({"float", nz, b + 2 * sizeof(float), sizeof(Vec3)});
    };
    vec3(f.position, "x", "y", "z");
    vec3(f.velocity, "vx", "vy", "vz");
    auto scalar = [&](const char* type, const char* name, const auto& v) {
        if (!v.empty()) columns.push_back({type, name, reinterpret_cast<const char*>(v.data()), sizeof(v[0])});
    };
    scalar("float", "density", f.density);
    scalar("float", "pressure", f.pressure);
    scalar("int", "boundary_id", f.boundaryId);

    std::string out;
    char line[256];
    std::snprintf(line, sizeof(line),
                  "ply\nformat binary_little_endian 1.0\ncomment orilla particles: time %.17g s, step %ld\n"
                  "element vertex %zu\n",
                  f.time, f.step, n);
    out += line;
    for (const Column& c : columns) out += std::string("property ") + c.type + " " + c.name + "\n";
    out += "end_header\n";
    const size_t header = out.size();
    out.resize(header + n * columns.size() * 4);
    char* dst = out.data() + header;
    for (size_t i = 0; i < n; ++i)
        for (const Column& c : columns) {
            std::memcpy(dst, c.base + i * c.stride, 4);
            dst += 4;
        }
    writeFileAtomic(path, out);
}

// [SECTION] PVD --------------------------------------------------------------------------------

void writePvd(const std::string& path, const std::vector<PvdEntry>& entries) {
    std::string xml = "<?xml version=\"1.0\"?>\n"
                      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                      "  <Collection>\n";
    char line[512];
    for (const PvdEntry& e : entries) {
        std::snprintf(line, sizeof(line),
                      "    <DataSet timestep=\"%.17g\" group=\"\" part=\"0\" file=\"%s\"/>\n", e.time,
                      e.file.c_str());
        xml += line;
    }
    xml += "  </Collection>\n</VTKFile>\n";
    writeFileAtomic(path, xml);
}

std::vector<PvdEntry> readPvd(const std::string& path) {
    std::vector<PvdEntry> entries;
    std::ifstream in(path);
    std::string line;
    // One DataSet per line, as writePvd writes them.
    auto attribute = [](const std::string& l, const std::string& name, std::string& value) {
        const std::string key = name + "=\"";
        const size_t at = l.find(key);
        if (at == std::string::npos) return false;
        const size_t from = at + key.size(), to = l.find('"', from);
        if (to == std::string::npos) return false;
        value = l.substr(from, to - from);
        return true;
    };
    while (std::getline(in, line)) {
        if (line.find("<DataSet") == std::string::npos) continue;
        std::string time, file;
        if (!attribute(line, "timestep", time) || !attribute(line, "file", file))
            throw Error(path + ": a DataSet without timestep or file");
        entries.push_back({std::strtod(time.c_str(), nullptr), file});
    }
    return entries;
}

}  // namespace orilla
