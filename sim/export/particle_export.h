// Particle files for other tools: one frame of the fluid particles (or of the boundary samples) as
// VTK XML UnstructuredGrid (.vtu, ParaView) and binary PLY, and the .pvd collection that lists a
// series of .vtu files with their times. Host only: the frame is copied off the simulation's
// backend first (the snapshot's copy path). Every file is written atomically (writeFileAtomic).
//
// VTU: version 1.0, header_type UInt64, little endian; every array is in the appended section as
// raw binary (<AppendedData encoding="raw">: "_", then per array a UInt64 byte count and the
// bytes; each DataArray's offset counts from the byte after "_"). Points are Float32 x, y, z, one
// VTK_VERTEX cell per particle (Int64 connectivity and offsets, UInt8 types), FieldData TimeValue
// (Float64, the simulated time) and Step (Int64, ascii).
//
// PLY: binary_little_endian 1.0, one `vertex` element of float properties
//   fluid:    x y z vx vy vz density pressure
//   boundary: x y z vx vy vz, then int boundary_id
// and a comment line with the simulated time and step.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/core/vec.h"

namespace orilla {

class Simulation;

// One frame of particles on the host. Fluid particles are in id order (row i is the particle
// with id i in every frame), boundary samples in the simulation's order.
struct ParticleFrame {
    double time = 0;  // [s] simulated time of the state
    long step = 0;
    std::vector<Vec3> position, velocity;  // [m], [m/s]
    // Fluid only (empty for boundary samples). Density and pressure are those of the last step's
    // force evaluation, as the renderer's colours show them; 0 before the first step.
    std::vector<Vec3> acceleration;         // [m/s^2] of the last step
    std::vector<float> density, pressure;   // [kg/m^3], [Pa]
    std::vector<uint32_t> id;
    // A restricting boundary model's per-particle fields (sim/fluid.h), empty for the others:
    // the outcome flags of the last restriction, P' and rho' (< 0 where none).
    std::vector<uint32_t> wallFlags;
    std::vector<float> wallPressure, wallDensity;
    // Boundary samples only: the index of the sample's boundary in the scene's list.
    std::vector<int32_t> boundaryId;

    size_t size() const { return position.size(); }
};

// The fluid particles of the simulation's current state (positions and velocities at time()).
ParticleFrame fluidFrame(Simulation& sim);
// The boundary samples where the walls are now; velocity: their boundary's rigid velocity.
ParticleFrame boundaryFrame(const Simulation& sim);

void writeVtu(const std::string& path, const ParticleFrame& frame);
void writePly(const std::string& path, const ParticleFrame& frame);

// One DataSet of a .pvd collection: a file (relative to the .pvd) and its time.
struct PvdEntry {
    double time = 0;
    std::string file;
};
void writePvd(const std::string& path, const std::vector<PvdEntry>& entries);
// The entries of a .pvd that writePvd wrote; none when the file does not exist.
std::vector<PvdEntry> readPvd(const std::string& path);

}  // namespace orilla
