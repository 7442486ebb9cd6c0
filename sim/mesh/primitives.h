// Procedural meshes (assets/meshes/, the tests): closed, outward-oriented triangle meshes unless
// said otherwise, and writers for OBJ, binary STL and PLY (triangles or points).
#pragma once

#include <string>
#include <vector>

#include "sim/mesh/mesh.h"

namespace orilla::mesh {

TriMesh makeBox(Vec3 lo, Vec3 hi);
TriMesh makeSphere(float radius, int subdivisions);            // icosphere, 20 * 4^n triangles
TriMesh makeCylinder(float radius, float height, int segments);  // axis z, base at z = 0
TriMesh makeTorus(float major, float minor, int segments, int sides);  // axis z
// An open shell (two-sided sheet): a cone from radius `top` at z = height to `bottom` at z = 0,
// open at both ends.
TriMesh makeFunnel(float top, float bottom, float height, int segments);
// A closed wedge: length along x, width along y, rising from 0 to `height` along x.
TriMesh makeRamp(float length, float width, float height);
// An open square sheet in the x-y plane at z = 0, `n` x `n` quads.
TriMesh makeSheet(float size, int n);

void writeObj(const TriMesh& m, const std::string& path);
void writeStl(const TriMesh& m, const std::string& path);  // binary
void writePlyPoints(const std::vector<Vec3>& points, const std::string& path);  // ascii

}  // namespace orilla::mesh
