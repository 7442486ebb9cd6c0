#include "sim/probes.h"

#include <algorithm>
#include <cmath>

#include "sim/core/error.h"
#include "sim/core/lanes.h"
#include "sim/core/parallel.h"
#include "sim/core/select.h"
#include "sim/simulation.h"

namespace orilla {

namespace {

enum PointKind : int { kPointPressure = 0, kPointHeight = 1, kPointWall = 2 };
constexpr int kProbeLanes = 8;

// The pressure the probes read: the one whose gradient holds the fluid. PCISPH's pressure force
// divides by rho0^2 (solver/forces.cpp), which is the standard form
// -sum_j m (p~_i/rho_i^2 + p~_j/rho_j^2) grad W_ij with p~ = p (rho/rho0)^2 — the same forces, so
// p~ is the pressure of the momentum equation (grad p~ = rho g at rest) and the one whose integral
// over the floor is the fluid's weight. A PCISPH tank at rest carries about eta of compression,
// so its own p reads about 2 eta low (the H/40 tank's floor force: 0.981 of the weight; docs/method.md,
// "The pressure the probes read"). WCSPH divides by the densities: its p is that pressure already.
struct ProbePressure {
    float invRho0Squared;  // 0: the solver's p as it is
    SPH_HOST_DEVICE float operator()(float p, float rho) const {
        return invRho0Squared > 0.f ? p * (rho * rho * invRho0Squared) : p;
    }
};

ProbePressure probePressure(const Simulation& sim) {
    const float rho0 = sim.scene().fluid.restDensity;
    return ProbePressure{sim.scene().solver.type == SolverType::Pcisph ? 1.f / (rho0 * rho0) : 0.f};
}

bool isPoint(const ProbeDesc& p) {
    return p.type == ProbeType::Pressure || p.type == ProbeType::Height || p.type == ProbeType::WallPressure;
}

// The wall normal into the fluid at a wall point: the probe's own, or the gradient of the signed
// distance just in front of the point (central differences on the host surfaces).
Vec3 wallNormal(const ProbeDesc& p, const std::vector<Surface>& surfaces, float spacing, int dim) {
    if (length2(p.normal) > 0.f) return p.normal / length(p.normal);
    const SurfaceList list{surfaces.data(), static_cast<int>(surfaces.size())};
    // Step off the wall along the gradient once, so that a corner point sees one face.
    Vec3 x = p.position, n;
    for (int it = 0; it < 2; ++it) {
        n = list.gradient(x, 0.05f * spacing, dim != 3);
        if (!(length(n) > 0.f)) break;
        n = n / length(n);
        x = p.position + n * (0.25f * spacing);
    }
    if (!(length(n) > 0.f))
        throw Error("probe '" + p.name + "': no wall surface near its position; give its normal");
    return n;
}

// The points of a wall_force patch and the wall area each stands for: a segment of half-width w
// along the wall (2-D, in the x-z plane) or a square of half-width w (3-D), sampled at midpoints
// a quarter spacing apart.
std::vector<Vec3> forcePatch(const ProbeDesc& p, Vec3 n, float spacing, int dim, double& area) {
    const float h = 0.25f * spacing, w = p.halfWidth;
    const int per = std::max(1, static_cast<int>(std::lround(2.f * w / h)));
    const float dh = 2.f * w / per;
    const Vec3 c = dim == 2 ? Vec3{p.position.x, 0.f, p.position.z} : p.position;
    std::vector<Vec3> pts;
    if (dim == 2) {
        const Vec3 t{n.z, 0.f, -n.x};
        for (int a = 0; a < per; ++a) pts.push_back(c + t * (-w + (a + 0.5f) * dh));
        area = dh;
        return pts;
    }
    const Vec3 other = std::fabs(n.x) < 0.9f ? Vec3{1.f, 0.f, 0.f} : Vec3{0.f, 1.f, 0.f};
    Vec3 t1 = cross(n, other);
    t1 = t1 / length(t1);
    const Vec3 t2 = cross(n, t1);
    for (int a = 0; a < per; ++a)
        for (int b = 0; b < per; ++b)
            pts.push_back(c + t1 * (-w + (a + 0.5f) * dh) + t2 * (-w + (b + 0.5f) * dh));
    area = double(dh) * dh;
    return pts;
}

}  // namespace

ProbeSet::ProbeSet(const SceneDesc& scene) : m_probes(scene.probes) {
    for (const auto& p : m_probes)
        if (p.type == ProbeType::WallProfile) m_profiles.push_back(p);
}

const char* ProbeSet::columnName(ProbeType type) {
    switch (type) {
        case ProbeType::Pressure:
        case ProbeType::WallPressure: return "pressure";
        case ProbeType::Height: return "height";
        case ProbeType::WallForce: return "force";
        case ProbeType::SurgeFront:
        case ProbeType::WallProfile: break;
    }
    return "front";
}

std::vector<double> ProbeSet::sample(Simulation& sim) const {
    std::vector<double> out(m_probes.size(), std::nan(""));
    if (m_probes.empty()) return out;
    const FluidView f = sim.fluidView();
    const GridView grid = sim.fluidGrid();
    const CubicSpline k = sim.kernel();
    const float m = f.mass, spacing = sim.scene().fluid.spacing;
    const bool flat = sim.scene().dimension == 2;
    const Box dom = sim.derived().domain;
    const ProbePressure pressureOf = probePressure(sim);

    const Vec3 gravity = flat ? Vec3{sim.scene().fluid.gravity.x, 0.f, sim.scene().fluid.gravity.z}
                              : sim.scene().fluid.gravity;
    std::vector<PointProbe> points;
    std::vector<size_t> first(m_probes.size(), 0), count(m_probes.size(), 0);  // of each probe's points
    // A height probe's points: the colour field down its vertical from the domain's top, a point
    // each quarter spacing, all evaluated at once (one GPU thread walking them in turn took
    // milliseconds a step); the host finds the first crossing of 0.5 from above.
    const float step = 0.25f * spacing;
    auto forEachHeightSample = [&](auto&& visit) {
        for (float z = dom.max.z; z >= dom.min.z; z -= step) visit(z);
    };
    std::vector<double> area(m_probes.size(), 0.0);
    std::vector<Surface> surfaces;
    for (size_t i = 0; i < m_probes.size(); ++i) {
        const ProbeDesc& p = m_probes[i];
        first[i] = points.size();
        if (isPoint(p)) {
            Vec3 at = p.position;
            if (flat) at.y = 0;
            if (p.type == ProbeType::Height)
                forEachHeightSample([&](float z) {
                    points.push_back(PointProbe{Vec3{at.x, at.y, z}, kPointHeight});
                });
            else
                points.push_back(
                    PointProbe{at, p.type == ProbeType::WallPressure ? kPointWall : kPointPressure});
        } else if (p.type == ProbeType::WallForce) {
            if (surfaces.empty()) surfaces = sim.hostSurfaces();
            const Vec3 n = wallNormal(p, surfaces, spacing, sim.scene().dimension);
            for (const Vec3& x : forcePatch(p, n, spacing, sim.scene().dimension, area[i]))
                points.push_back(PointProbe{x, kPointWall});
        }
        count[i] = points.size() - first[i];
    }
    if (!points.empty()) {
        // Kept between samples: an allocation each step cost more than the kernel.
        if (m_points.backend() != sim.backend() || m_points.size() != points.size()) {
            m_points.setBackend(sim.backend());
            m_values.setBackend(sim.backend());
            m_values.resize(points.size());
        }
        m_points.upload(points);
        const PointProbe* pin = m_points.data();
        float* pout = m_values.data();
        // kProbeLanes threads share each point's walk (sim/core/lanes.h): a height gauge is a few
        // hundred points, and one thread each ran the 1M dam break's probe kernel at 4 % occupancy,
        // 0.11 ms of every 4.4 ms step on an H100. The CPU adds in the lanes' order: the same bits.
        parallelForSelected(
            sim.backend(), "probes.points", IndexList{nullptr, static_cast<int>(points.size())}, kProbeLanes,
            SPH_LAMBDA(int q, Lanes lanes) {
                const PointProbe pr = pin[q];
                if (pr.kind == kPointWall) {
                    // Adami et al. 2012, eq. 27 with a_w = 0.
                    LaneSum<float> sumW(lanes), sumP(lanes), colourW(lanes);
                    LaneSum<Vec3> sumRho(lanes);
                    grid.forEachNeighborOnLanes(pr.position, k.supportRadius2, lanes,
                                                [&](int j, Vec3 rwj, float r2, int slot) {
                                                    const float w = k.W(sqrtf(r2));
                                                    sumW.at(slot) += w;
                                                    sumP.at(slot) += pressureOf(f.p[j], f.rho[j]) * w;
                                                    sumRho.at(slot) += rwj * (f.rho[j] * w);  // x_w - x_j
                                                    colourW.at(slot) += m / f.rho[j] * w;
                                                });
                    const float w = sumW.total(), p = sumP.total(), c = colourW.total();
                    const Vec3 rho = sumRho.total();
                    if (lanes.leader()) pout[q] = c >= 0.1f ? (p + dot(gravity, rho)) / w : nanf("");
                    return;
                }
                LaneSum<float> colourSum(lanes), pressureSum(lanes);
                grid.forEachNeighborOnLanes(pr.position, k.supportRadius2, lanes,
                                            [&](int j, Vec3, float r2, int slot) {
                                                const float w = m / f.rho[j] * k.W(sqrtf(r2));
                                                colourSum.at(slot) += w;
                                                pressureSum.at(slot) += w * pressureOf(f.p[j], f.rho[j]);
                                            });
                const float colour = colourSum.total(), pressure = pressureSum.total();
                if (lanes.leader())
                    pout[q] = pr.kind == kPointHeight ? colour : colour >= 0.5f ? pressure / colour : nanf("");
            });
        const std::vector<float> v = m_values.download();
        for (size_t i = 0; i < m_probes.size(); ++i) {
            if (m_probes[i].type == ProbeType::Height) {
                // The first sample from the top inside the fluid, and the linear interpolation of
                // the 0.5 crossing between it and the sample above.
                size_t q = first[i];
                float above = 0.f, height = nanf("");
                bool found = false;
                forEachHeightSample([&](float z) {
                    const float colour = v[q++];
                    if (found) return;
                    if (colour >= 0.5f) {
                        const float t = z + step <= dom.max.z ? (colour - 0.5f) / (colour - above) : 0.f;
                        height = z + t * step;
                        found = true;
                    }
                    above = colour;
                });
                out[i] = height;
                continue;
            }
            if (isPoint(m_probes[i])) out[i] = v[first[i]];
            if (m_probes[i].type != ProbeType::WallForce) continue;
            // The force the fluid's pressure puts on the patch: a dry point carries none.
            double force = 0;
            for (size_t q = first[i]; q < first[i] + count[i]; ++q)
                if (std::isfinite(v[q])) force += double(v[q]) * area[i];
            out[i] = force;
        }
    }
    for (size_t i = 0; i < m_probes.size(); ++i) {
        if (m_probes[i].type != ProbeType::SurgeFront) continue;
        const float floorZ = m_probes[i].floor, limit = 2.f * spacing;
        const float front = reduce(
            sim.backend(), "probes.front", f.n, -kHuge,
            SPH_LAMBDA(int j) {
                const Vec4 x = f.xEval[j];
                return (x.z - floorZ < limit && f.neighbours[j] >= 5) ? x.x : -kHuge;
            },
            SPH_LAMBDA(float a, float b) { return maxOf(a, b); });
        // The front: the outermost centre plus the particle's radius R_f.
        out[i] =
            front > -kHuge ? front + double(sim.derived().particleRadius) - m_probes[i].origin : std::nan("");
    }
    return out;
}

// wall_profile: per particle, its distance d from the wall plane along the normal when it lies
// in the patch (NaN otherwise), its pressure, its height against gravity, and that height again
// for the free-surface estimate when it has at least 5 neighbours (-inf otherwise); the host
// bins them. One read-back of n float4 per profile and sample.
std::vector<WallProfile> ProbeSet::profiles(Simulation& sim) const {
    std::vector<WallProfile> out;
    if (m_profiles.empty()) return out;
    const FluidView f = sim.fluidView();
    const SceneDesc& scene = sim.scene();
    const float spacing = scene.fluid.spacing, rf = sim.derived().particleRadius;
    const int dim = scene.dimension;
    const float g = length(scene.fluid.gravity), rho0 = scene.fluid.restDensity;
    const Vec3 up = g > 0.f ? scene.fluid.gravity / -g : Vec3{0.f, 0.f, 1.f};
    const std::vector<Surface> surfaces = sim.hostSurfaces();
    Buffer<Vec4> perParticle(sim.backend(), static_cast<size_t>(f.n));
    Vec4* pp = perParticle.data();
    const ProbePressure pressureOf = probePressure(sim);
    for (const ProbeDesc& pr : m_profiles) {
        const Vec3 c = dim == 2 ? Vec3{pr.position.x, 0.f, pr.position.z} : pr.position;
        const Vec3 n = wallNormal(pr, surfaces, spacing, dim);
        const float depth = pr.depth > 0.f ? pr.depth : 8.f * spacing, w = pr.halfWidth;
        parallelFor(sim.backend(), "probes.wall_profile", f.n, SPH_LAMBDA(int i) {
            const Vec3 x = xyz(f.xEval[i]);
            const Vec3 rel = x - c;
            const float d = dot(rel, n);
            const float lateral = length(rel - n * d);
            const bool in = d < depth && lateral <= w;
            const float z = dot(x, up);
            pp[i] =
                Vec4{in ? d : nanf(""), pressureOf(f.p[i], f.rho[i]), z, f.neighbours[i] >= 5 ? z : -kHuge};
        });
        const std::vector<Vec4> v = perParticle.download();
        WallProfile prof;
        float top = -kHuge;
        for (const Vec4& e : v) top = std::max(top, e.w);
        prof.surface = top + rf;
        const int bins = std::max(1, static_cast<int>(std::ceil(depth / (WallProfile::kBin * spacing))));
        std::vector<double> count(bins, 0), psum(bins, 0), hsum(bins, 0);
        std::vector<float> ds;
        long within[WallProfile::kCounts] = {};
        for (const Vec4& e : v) {
            if (!std::isfinite(e.x)) continue;
            ds.push_back(e.x);
            const int b = std::clamp(static_cast<int>(std::floor(e.x / (WallProfile::kBin * spacing))), 0,
                                     bins - 1);
            count[b] += 1;
            psum[b] += e.y;
            hsum[b] += rho0 * g * (prof.surface - e.z);
            for (int k = 0; k < WallProfile::kCounts; ++k)
                if (e.x < (k + 1) * spacing) ++within[k];
        }
        // Particles per unit of wall area and of distance at the rest number density 1/s^D.
        const double area = dim == 3 ? M_PI * double(w) * w : 2.0 * w;
        const double perLength = area / std::pow(double(spacing), dim);
        for (int b = 0; b < bins; ++b) {
            prof.density.push_back(count[b] / (perLength * WallProfile::kBin * spacing));
            prof.pressure.push_back(count[b] > 0 ? psum[b] / count[b] : std::nan(""));
            prof.hydrostatic.push_back(count[b] > 0 ? hsum[b] / count[b] : std::nan(""));
        }
        for (int k = 0; k < WallProfile::kCounts; ++k)
            prof.count[k] = within[k] / (perLength * (k + 1) * spacing);
        // Layers: the first is every particle within half a spacing of the closest one; the second
        // every particle from half a spacing to 1.5 spacings beyond the first's mean.
        prof.layerSpacing = prof.firstLayer = std::nan("");
        if (!ds.empty()) {
            const float dmin = *std::min_element(ds.begin(), ds.end());
            double s1 = 0, s2 = 0;
            long n1 = 0, n2 = 0;
            for (float d : ds)
                if (d < dmin + 0.5f * spacing) s1 += d, ++n1;
            const double d1 = s1 / n1;
            for (float d : ds)
                if (d >= d1 + 0.5 * spacing && d < d1 + 1.5 * spacing) s2 += d, ++n2;
            prof.firstLayer = d1 / spacing;
            if (n2 > 0) prof.layerSpacing = (s2 / n2 - d1) / spacing;
        }
        out.push_back(std::move(prof));
    }
    return out;
}

std::vector<std::string> ProbeSet::profileMetricNames() const {
    std::vector<std::string> names;
    for (const ProbeDesc& p : m_profiles) {
        for (int k = 1; k <= WallProfile::kCounts; ++k)
            names.push_back(p.name + "_count_" + std::to_string(k) + "dp");
        names.push_back(p.name + "_layer_spacing");
    }
    return names;
}

std::vector<double> ProbeSet::profileMetrics(const std::vector<WallProfile>& profiles) {
    std::vector<double> v;
    for (const WallProfile& p : profiles) {
        for (int k = 0; k < WallProfile::kCounts; ++k) v.push_back(p.count[k]);
        v.push_back(p.layerSpacing);
    }
    return v;
}

}  // namespace orilla
