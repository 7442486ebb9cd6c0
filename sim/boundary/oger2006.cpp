// The Oger 2006 model's host side: per step the nearest wall plane of every particle (the ghosts
// are built inside the solver's neighbour loops, oger2006.h).
#include "sim/boundary/oger2006.h"

#include "sim/boundary/boundary_model.h"
#include "sim/core/parallel.h"

namespace orilla {

namespace {

class Oger2006Model : public BoundaryModel {
public:
    Oger2006Model(const SceneDesc& s, float soundSpeed) : m_scene(s), m_soundSpeed(soundSpeed) {}
    const char* name() const override { return "oger2006"; }
    // The samples only draw the walls (the ghosts mirror the fluid across the exact planes).
    float defaultSampleOffset(float) const override { return 0.f; }
    void initialize(Backend backend, BoundarySet&, const CubicSpline& kernel) override {
        m_kernel = kernel;
        m_plane.setBackend(backend);
        m_nearest.setBackend(backend);
        m_fitted.setBackend(backend);
        m_nearSurface.setBackend(backend);
    }
    bool fittedPlanes() const { return m_scene.boundary.oger2006.planes == WallGeometry::Samples; }
    void prepare(Backend backend, const FluidView& f, const GridView& fluidGrid,
                 const BoundaryView& wall) override {
        m_fluid = f;
        m_grid = fluidGrid;
        if (fittedPlanes()) {
            // The walls as particles: every particle's planes fitted to the samples near it.
            if (m_fitted.size() != static_cast<size_t>(f.n)) m_fitted.resize(f.n);
            FittedPlanes* fitted = m_fitted.data();
            const Vec4* x = f.xEval;
            const CubicSpline k = m_kernel;
            const bool flat2 = flat();
            parallelFor(backend, "oger2006.plane_fit", f.n, SPH_LAMBDA(int i) {
                fitted[i] = fitPlanes(wall, k, xyz(x[i]), flat2);
            });
            return;
        }
        const Vec4* xEval = f.xEval;
        const SurfaceList surfaces = wall.surfaces;
        const float far = m_kernel.supportRadius, e = 1e-3f * far;
        const bool flat = m_scene.dimension == 2;
        if (!storesPlanes()) {  // container boxes: a byte a particle, the planes evaluated where read
            if (m_nearSurface.size() != static_cast<size_t>(f.n)) m_nearSurface.resize(f.n);
            unsigned char* nearSurface = m_nearSurface.data();
            parallelFor(backend, "oger2006.near_surface", f.n, SPH_LAMBDA(int i) {
                nearSurface[i] = surfaces.within<true>(xyz(xEval[i]), far);
            });
            return;
        }
        if (m_plane.size() != static_cast<size_t>(f.n)) m_plane.resize(f.n), m_nearest.resize(f.n);
        Vec4* plane = m_plane.data();
        int* nearest = m_nearest.data();
        parallelFor(backend, "oger2006.planes", f.n, SPH_LAMBDA(int i) {
            plane[i] = surfaces.nearestPlaneAndObstacle(xyz(xEval[i]), e, flat, far, nearest + i);
        });
    }
    bool wallTermsAreGhostWalks() const override { return true; }
    BoundaryTerms terms(const BoundaryView& wall, const CubicSpline& kernel) const override {
        if (!fittedPlanes() && !storesPlanes()) return termsOf<Oger2006BoxTerms>(wall, kernel);
        return termsOf<Oger2006Terms>(wall, kernel);
    }
    template <class Terms>
    Terms termsOf(const BoundaryView& wall, const CubicSpline& kernel) const {
        const Oger2006Params& p = m_scene.boundary.oger2006;
        Terms t;
        const NearestPlanes planes = NearestPlanes::make(m_plane.size() ? m_plane.data() : nullptr,
                                                         m_nearSurface.data(), wall.surfaces,
                                                         kernel.supportRadius, flat());
        t.ghosts = decltype(t.ghosts)::make(wall.surfaces, m_grid, m_fluid, planes, m_nearest.data(),
                                            m_scene.fluid.restDensity,
                                            p.hydrostatic ? gravityOf(m_scene) : Vec3{}, kernel, flat());
        if (fittedPlanes()) t.ghosts.fitted = m_fitted.data();
        t.v = m_fluid.v;
        t.rho = m_fluid.rho;
        t.noSlip = p.slip == GhostSlip::NoSlip;
        t.alpha = p.alpha;
        t.soundSpeed = m_soundSpeed;
        return t;
    }

private:
    SceneDesc m_scene;
    float m_soundSpeed;
    CubicSpline m_kernel;
    FluidView m_fluid;
    GridView m_grid;
    bool flat() const { return m_scene.dimension == 2; }
    // Container boxes: the planes are evaluated where read (NearestPlanes), not stored.
    bool storesPlanes() const { return !wallsAreContainerBoxes(m_scene); }
    // Per particle at xEval: (grad phi, phi) of the nearest surface, and the nearest obstacle
    // (SurfaceList::nearestPlaneAndObstacle).
    Buffer<Vec4> m_plane;
    Buffer<int> m_nearest;
    Buffer<unsigned char> m_nearSurface;  // container boxes: a surface within the support (NearestPlanes)
    Buffer<FittedPlanes> m_fitted;  // planes samples: per particle at xEval
};

}  // namespace

std::unique_ptr<BoundaryModel> makeOger2006(const SceneDesc& scene, const DerivedParams& derived) {
    return std::make_unique<Oger2006Model>(scene, derived.soundSpeed);
}

}  // namespace orilla
