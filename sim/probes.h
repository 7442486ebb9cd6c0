// Probes: point pressure sensors, height gauges and the surge front, sampled on the state at which
// the last step evaluated its forces (Simulation::fluidView / evalTime).
//  - pressure: Shepard-normalised SPH interpolation of the pressure at the point,
//    sum_j V_j p_j W / sum_j V_j W (V_j = m/rho_j); NaN where the point is dry (sum V_j W < 0.5).
//    Every probe reads the pressure of the momentum equation: WCSPH's p, PCISPH's p (rho/rho0)^2
//    (its forces divide by rho0^2; probes.cpp, ProbePressure).
//  - height: the free surface above (x, y): the highest z where the colour field sum_j V_j W
//    reaches 0.5, scanned downwards in steps of spacing/4 and interpolated.
//  - surge_front: the largest x (+ half a spacing) of particles within 2 spacings of the floor
//    that have at least 5 fluid neighbours, minus `origin`.
//  - wall_pressure: the pressure a membrane at the wall point would read, extrapolated from the
//    fluid along gravity [Adami, Hu & Adams 2012, J. Comput. Phys. 231:7057, eq. 27]:
//    p_w = (sum_f p_f W_wf + g . sum_f rho_f (x_w - x_f) W_wf) / sum_f W_wf (a static wall, a_w = 0);
//    the fluid only, so it reads every boundary method alike, at a flat wall and in a corner.
//    NaN where the point is dry (sum_f V_f W_wf < 0.1).
//  - wall_force: the force of the fluid's pressure on a wall patch (a segment of half-width
//    half_width in 2-D, per unit depth [N/m]; a square in 3-D [N]): the wall_pressure sensor
//    integrated over the patch by the midpoint rule at a quarter of a spacing (dry points read 0).
//  - wall_profile: the near-wall structure over a wall patch (a disc of radius half_width in
//    3-D, a segment in 2-D) — number density n(d)/n0 and mean pressure against hydrostatic in
//    bins of 0.25 spacings of distance d from the wall, the count within k spacings against
//    k spacings' worth of the rest number density n0 = 1/s^D (k = 1..6), and the spacing of the
//    first two layers (WallProfile below; docs/method.md, "Near-wall profiles").
#pragma once

#include <string>
#include <vector>

#include "sim/core/memory.h"
#include "sim/scene.h"

namespace orilla {

class Simulation;

// One sample of a wall_profile probe.
struct WallProfile {
    static constexpr int kCounts = 6;      // integrated counts within k = 1..6 spacings
    static constexpr float kBin = 0.25f;   // bin width [spacings]
    std::vector<double> density;      // per bin: n(d) / n0
    std::vector<double> pressure;     // per bin: mean pressure [Pa] (ProbePressure; NaN where empty)
    std::vector<double> hydrostatic;  // per bin: mean rho0 |g| (z_s - z) of the same particles [Pa]
    double count[kCounts] = {};       // particles within k spacings / (k spacings' worth of n0)
    double layerSpacing = 0;          // mean d of the second layer minus the first [spacings]
    double firstLayer = 0;            // mean d of the first layer [spacings]
    double surface = 0;               // z_s: the highest fluid particle with >= 5 neighbours + R_f
};

// A point the probes evaluate a field at (kind: probes.cpp's PointKind).
struct PointProbe {
    Vec3 position;
    int kind = 0;
};

class ProbeSet {
public:
    explicit ProbeSet(const SceneDesc& scene);
    const std::vector<ProbeDesc>& probes() const { return m_probes; }
    const std::vector<ProbeDesc>& profileProbes() const { return m_profiles; }
    // One value per probe, in scene order (NaN for a wall_profile: see profiles()).
    std::vector<double> sample(Simulation& sim) const;
    // One profile per wall_profile probe, in the order of profileProbes().
    std::vector<WallProfile> profiles(Simulation& sim) const;
    static const char* columnName(ProbeType type);  // of probes/<name>.csv: pressure, height, ...
    // The metrics.csv columns of the profiles (k = 1..6 counts, layer spacing) and their values.
    std::vector<std::string> profileMetricNames() const;
    static std::vector<double> profileMetrics(const std::vector<WallProfile>& profiles);

private:
    std::vector<ProbeDesc> m_probes, m_profiles;
    mutable Buffer<PointProbe> m_points;  // sample()'s points and values on the backend
    mutable Buffer<float> m_values;
};

}  // namespace orilla
