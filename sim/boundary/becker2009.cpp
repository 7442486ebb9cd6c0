// The Becker 2009 model's host side: the wall geometry of every particle (prepare) and the direct
// forcing after the step (finish), with its force on the walls as metrics.
#include "sim/boundary/becker2009.h"

#include <cmath>

#include "sim/boundary/boundary_model.h"
#include "sim/boundary/plane_fit.h"
#include "sim/boundary/wall_fraction.h"
#include "sim/core/parallel.h"

namespace orilla {

// The direct-forcing sums of a step (a reduction; at namespace scope for nvcc's extended lambdas).
struct DirectForcing {
    long long contacts = 0;
    double fx = 0, fy = 0, fz = 0;  // sum_i m (v_target - v*) / dt: the walls' force on the fluid
};

namespace {

constexpr uint32_t kBeckerContact = 1u;  // wallFlags: the direct forcing moved the particle

class Becker2009Model : public BoundaryModel {
public:
    Becker2009Model(const SceneDesc& s, const DerivedParams& d)
        : m_scene(s), m_particleRadius(d.particleRadius) {}
    const char* name() const override { return "becker2009"; }
    // The samples only draw the walls (the planes come from the exact geometry).
    float defaultSampleOffset(float) const override { return 0.f; }
    // The first layer starts at the contact distance d_c = R_f (baselines.md, step 3).
    float restDistance(const CubicSpline&, const DerivedParams& d, float, int) const override {
        return d.particleRadius;
    }
    void initialize(Backend backend, BoundarySet&, const CubicSpline& kernel) override {
        m_kernel = kernel;
        m_table = WallFraction::make(kernel, m_scene.dimension, m_scene.fluid.spacing);
        for (Buffer<Vec4>* b : {&m_plane, &m_fraction}) b->setBackend(backend);
    }
    void prepare(Backend backend, const FluidView& f, const GridView& fluidGrid,
                 const BoundaryView& wall) override {
        m_fluid = f;
        m_grid = fluidGrid;
        const bool withFraction = density() == BeckerDensity::KernelFraction;
        if (m_plane.size() != static_cast<size_t>(f.n)) {
            m_plane.resize(f.n);
            m_fraction.resize(withFraction ? f.n : 0);
        }
        Vec4* plane = m_plane.data();
        Vec4* fraction = withFraction ? m_fraction.data() : nullptr;
        const Vec4* xEval = f.xEval;
        const SurfaceList surfaces = wall.surfaces;
        const WallFraction table = m_table;
        const float far = m_kernel.supportRadius, e = 1e-3f * far;
        const bool flat = m_scene.dimension == 2;
        parallelFor(backend, "becker2009.wall_geometry", f.n, SPH_LAMBDA(int i) {
            const Vec3 x = xyz(xEval[i]);
            plane[i] = surfaces.nearestPlane(x, e, flat, far);
            if (fraction) fraction[i] = table.packedFraction(surfaces, x, plane[i].w, far);
        });
    }
    BoundaryTerms terms(const BoundaryView&, const CubicSpline& kernel) const override {
        Becker2009Terms t;
        t.mode = density();
        t.solverContact =
            m_scene.boundary.becker2009.solverContact && m_scene.solver.type == SolverType::Pcisph;
        t.restDensity = m_scene.fluid.restDensity;
        t.mass = m_fluid.mass;
        t.contact = contactDistance();
        t.farFromWalls = kernel.supportRadius;
        t.xEval = m_fluid.xEval;
        t.fraction = m_fraction.data();
        t.plane = m_plane.data();
        t.lastDensity = m_fluid.rhoWall;
        t.grid = m_grid;
        t.kernel = kernel;
        return t;
    }
    bool restricts() const override { return true; }
    // rhoWall carries the last step's density through the sort (shepard), wallFlags the contacts.
    WallCoupling coupling() const override {
        WallCoupling w;
        w.usesWallFields = true;
        return w;
    }
    // The direct forcing runs once the walls are at t_{n+1} (finish), so that a particle is put
    // at d_c from where the wall is at the end of the step.
    void restrictMotion(StepContext&) override {}
    void afterWallsMoved(StepContext& ctx) override;
    std::vector<std::string> metricNames() const override {
        return {"becker_contacts", "becker_wall_force_x", "becker_wall_force_y", "becker_wall_force_z"};
    }
    std::vector<double> metrics() const override { return m_metrics; }

private:
    BeckerDensity density() const { return m_scene.boundary.becker2009.density; }
    float contactDistance() const { return m_particleRadius; }  // d_c = R_f

    SceneDesc m_scene;
    float m_particleRadius = 0;
    CubicSpline m_kernel;
    WallFraction m_table;
    FluidView m_fluid;
    GridView m_grid;
    Buffer<Vec4> m_plane, m_fraction;  // per particle at xEval (prepare)
    std::vector<double> m_metrics = std::vector<double>(4, 0.0);
};

// Direct forcing (baselines.md, "Becker 2009", steps 3-5): every particle's free end state
// (x*, v*) against the wall planes taken at its start point x^n (or, when no wall lies within the
// support there, at the first point of the segment x^n -> x* that has one, in quarter-support
// steps), so that a step that crosses a thin wall is still caught. At contact (plane distance of
// x* below d_c) the particle moves along n to d_c and, when approaching, gets the target velocity
// u_b - eps v_n + c_slip v_t; planes one after the other, up to max_iter detection passes.
void Becker2009Model::afterWallsMoved(StepContext& ctx) {
    const Becker2009Params& p = m_scene.boundary.becker2009;
    const FluidView f = ctx.fluid;
    const Vec4* xStart = ctx.end.startPosition;
    const Vec4* vStart = ctx.end.startVelocity;
    Vec4* xOut = ctx.end.restrictedPosition;
    Vec4* vOut = ctx.end.restrictedVelocity;
    const SurfaceList surfaces = ctx.boundary.surfaces;
    const float far = ctx.kernel.supportRadius, e = 1e-3f * far, dt = ctx.dt;
    const float contact = contactDistance(), restitution = p.restitution, slip = p.slip;
    const int maxIter = p.maxIterations;
    const bool flat = ctx.dimension == 2;
    const bool shepard = density() == BeckerDensity::Shepard;
    const bool fitted = p.planes == WallGeometry::Samples;  // the walls as particles (plane_fit.h)
    const BoundaryView wall = ctx.boundary;
    const CubicSpline kernel = ctx.kernel;
    parallelFor(ctx.backend, "becker2009.direct_forcing", f.n, SPH_LAMBDA(int i) {
        const Vec3 x0 = xyz(xStart[i]), vs = xyz(f.v[i]);
        Vec3 x = xyz(f.x[i]), v = vs;
        if (shepard) f.rhoWall[i] = f.rho[i];
        uint32_t flags = 0;
        // The reference point of the planes.
        Vec3 ref = x0;
        // planes samples: the planes fitted to the samples within the support of ref.
        FittedPlanes fp;
        auto wallNear = [&](Vec3 q) {
            if (!fitted) return surfaces.signedDistance(q) < far;
            fp = fitPlanes(wall, kernel, q, flat);
            return fp.count > 0;
        };
        bool seen = wallNear(x0);
        if (!seen) {
            const Vec3 s = x - x0;
            const int steps = static_cast<int>(ceilf(length(s) / (0.25f * far)));
            for (int k = 1; k <= steps && !seen; ++k) {
                ref = x0 + s * (float(k) / float(steps));
                seen = wallNear(ref);
            }
        }
        auto forEachPlane = [&](auto&& visit) {
            if (!fitted) return forEachContactPlane(surfaces, ref, far, e, flat, visit);
            for (int a = 0; a < fp.count; ++a) {
                const Vec3 n = xyz(fp.plane[a]);
                const float phi = dot(n, ref) - fp.plane[a].w;
                visit(ContactPlane{n, phi, surfaces.items[fp.boundary[a]].velocityAt(ref - n * phi)});
            }
        };
        if (seen) {
            for (int iter = 0; iter < maxIter; ++iter) {
                bool any = false;
                forEachPlane([&](const ContactPlane& pl) {
                    const float dist = pl.phi + dot(pl.n, x - ref);
                    if (!(dist < contact)) return;
                    x += pl.n * (contact - dist);
                    const Vec3 rel = v - pl.velocity;
                    const float vn = dot(rel, pl.n);
                    if (vn < 0.f) {
                        const Vec3 normal = pl.n * vn;
                        v = pl.velocity + normal * (-restitution) + (rel - normal) * slip;
                    }
                    any = true;
                });
                if (!any) break;
                flags |= kBeckerContact;
            }
        }
        if (flat) x.y = 0.f, v.y = 0.f;
        xOut[i] = toVec4(x);
        vOut[i] = toVec4(v);
        f.wallFlags[i] = flags;
        if (flags && vStart && f.a) f.a[i] = toVec4((v - xyz(vStart[i])) / dt);
    });

    const Vec4* v1 = vOut;
    const float m = f.mass;
    const uint32_t* flagsArray = f.wallFlags;
    const DirectForcing sum = reduce(
        ctx.backend, "becker2009.metrics", f.n, DirectForcing{},
        SPH_LAMBDA(int i) {
            DirectForcing d;
            if (!flagsArray[i]) return d;
            const Vec3 force = (xyz(v1[i]) - xyz(f.v[i])) * (m / dt);
            d.contacts = 1;
            d.fx = force.x, d.fy = force.y, d.fz = force.z;
            return d;
        },
        SPH_LAMBDA(DirectForcing a, DirectForcing b) {
            a.contacts += b.contacts;
            a.fx += b.fx, a.fy += b.fy, a.fz += b.fz;
            return a;
        });
    // The fluid's force on the walls: minus the walls' force on the fluid (Newton's third law).
    m_metrics = {static_cast<double>(sum.contacts), -sum.fx, -sum.fy, -sum.fz};
}

}  // namespace

std::unique_ptr<BoundaryModel> makeBecker2009(const SceneDesc& scene, const DerivedParams& derived) {
    return std::make_unique<Becker2009Model>(scene, derived);
}

}  // namespace orilla
