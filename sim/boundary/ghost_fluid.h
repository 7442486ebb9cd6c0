// The ghost fluid: the fluid itself mirrored across the wall planes within the support of a
// particle, built on the fly inside the neighbour loop (no ghost buffer). Oger et al. 2006's ghost
// particles (after Colagrossi & Landrini 2003), with the hydrostatic correction of the ghost
// pressure [Adami, Hu & Adams 2012]. Used by Oger 2006 (oger2006.h) and as the near-wall
// correction of Perea-Cordero (wall_density / wall_force ghost; docs/method.md, "The ghost fluid").
#pragma once

#include "sim/boundary/plane_fit.h"
#include "sim/boundary/surface.h"
#include "sim/core/lanes.h"
#include "sim/core/memory.h"
#include "sim/fluid.h"
#include "sim/grid.h"
#include "sim/kernel.h"

namespace orilla {

// The wall planes within the support of a particle: phi_a(x) = n_a . x - c_a, n_a into the fluid,
// u_a the wall's velocity.
struct WallPlanes {
    int count = 0;
    int obstacles = 0;  // bit a: plane a is that of a mesh or an obstacle box
    Vec3 n[3], u[3];
    float c[3] = {0, 0, 0};
    SPH_HOST_DEVICE void addPlane(Vec3 normal, float offset, Vec3 velocity, bool obstacle) {
        if (count == 3) return;
        n[count] = normal;
        u[count] = velocity;
        c[count] = offset;
        if (obstacle) obstacles |= 1 << count;
        ++count;
    }
    // The plane through the point at distance phi in front of it (x - phi n lies on it).
    SPH_HOST_DEVICE void add(Vec3 normal, Vec3 x, float phi, Vec3 velocity, bool obstacle = false) {
        addPlane(normal, dot(normal, x) - phi, velocity, obstacle);
    }
    // The image of y under the reflections of the planes in `mask` (a subset of mutually
    // orthogonal planes: their reflections commute and the image is an involution).
    SPH_HOST_DEVICE Vec3 reflect(Vec3 y, int mask) const {
        for (int a = 0; a < count; ++a)
            if (mask & (1 << a)) y -= n[a] * (2.f * (dot(n[a], y) - c[a]));
        return y;
    }
    // Free slip: the normal part of the velocity relative to each wall reflected; no slip:
    // u_G = 2 U_w - u_j (one reflection, corner ghosts included: composing two would give +u_j).
    SPH_HOST_DEVICE Vec3 reflectVelocity(Vec3 v, int mask, bool noSlip) const {
        for (int a = 0; a < count; ++a) {
            if (!(mask & (1 << a))) continue;
            if (noSlip) return u[a] * 2.f - v;
            v -= n[a] * (2.f * dot(v - u[a], n[a]));
        }
        return v;
    }
    SPH_HOST_DEVICE bool inFront(Vec3 y, int mask) const {
        for (int a = 0; a < count; ++a)
            if ((mask & (1 << a)) && dot(n[a], y) - c[a] < 0.f) return false;
        return true;
    }
    // Planes a and b meet at an angle other than 90 degrees (1e-3: the sample fits of two box faces
    // are orthogonal to float rounding).
    SPH_HOST_DEVICE bool meetSkew(int a, int b) const { return fabsf(dot(n[a], n[b])) > 1e-3f; }
    // Corner ghosts only across orthogonal planes (box faces); a mesh plane meeting a face at
    // another angle gets its single images.
    SPH_HOST_DEVICE bool orthogonal(int mask) const {
        for (int a = 0; a < count; ++a)
            for (int b = a + 1; b < count; ++b)
                if ((mask & (1 << a)) && (mask & (1 << b)) && meetSkew(a, b)) return false;
        return true;
    }
    // The planes that meet another plane of the set at an angle other than 90 degrees (bit a).
    SPH_HOST_DEVICE int skewPlanes() const {
        int planes = 0;
        for (int a = 0; a < count; ++a)
            for (int b = a + 1; b < count; ++b)
                if (meetSkew(a, b)) planes |= (1 << a) | (1 << b);
        return planes;
    }
    // Where two planes meet at an obtuse fluid angle (the 135 degree toe of a ramp on the floor)
    // the solid behind both is covered by the images across either: the reflections of a
    // 135 degree wedge cover 270 degrees of its 225 degree complement, so 45 degrees of it twice.
    // An image across plane a that is also one of b's (behind b, and its mirror across b lies in
    // front of every plane: fluid that b mirrors) and lies nearer b than a is left to b's images:
    // the bisector splits the overlap and every point of it is counted once. (Behind b but not
    // one of b's images — a 135 degree toe's solid between 225 and 270 degrees — it stays: taking
    // it away left a hole that pumped 40 times the kinetic energy into a resting slab.)
    SPH_HOST_DEVICE bool leftToAnotherPlane(Vec3 g, int mask, int skew) const {
        for (int a = 0; a < count; ++a) {
            if (!(mask & skew & (1 << a))) continue;
            const float behindA = c[a] - dot(n[a], g);
            for (int b = 0; b < count; ++b) {
                if ((mask & (1 << b)) || !meetSkew(a, b)) continue;
                const float behindB = c[b] - dot(n[b], g);
                if (behindB > 0.f && behindB < behindA &&
                    inFront(g + n[b] * (2.f * behindB), (1 << count) - 1))
                    return true;
            }
        }
        return false;
    }
};

// The image of fluid at y across the planes in `mask`, if it has one there: only fluid in front
// of the planes is mirrored (beyond a convex edge of a mesh, fluid behind the nearest face's plane
// would be mirrored into the fluid, and a particle behind a wall has no ghost: it is counted as
// penetrating), and an image left to a skew plane's images is not one.
SPH_HOST_DEVICE inline bool imageOf(const WallPlanes& w, Vec3 y, int mask, int skew, Vec3& g) {
    if (!w.inFront(y, mask)) return false;
    g = w.reflect(y, mask);
    return !(skew && w.leftToAnotherPlane(g, mask, skew));
}

// The wall particles' ghosts at the evaluation state (with the neighbour list,
// search.neighbour_list): the density pass's wall kernel records each ghost its walk finds
// within the support, as (j, mask), and the step's later wall kernels at the same positions (the
// pressure forces of every iteration, Oger's viscosity) read them instead of walking the images'
// cells. The same ghosts in the same order, the same image and r2 computed the same way: every
// sum at the evaluation positions is bit-identical with and without it. With the predicted
// density over the list (search.list_predicted_density) PCISPH's correction reads it too, at the
// prediction: a ghost that enters the support within the step is dropped there, as the fluid's
// list drops its pairs (docs/method.md, "Neighbour lists").
//
// A row per position in the step's wall selection (Lanes::row) and a stream per lane of it: lane
// s keeps the ghosts it visits, in its walk's order, so each lane's sum is its walk's on either
// backend (lanes.h). A stream whose ghosts do not fit (count > perStream) is not stored: that lane
// walks its share, so the list is never wrong, only slower there.
struct GhostListView {
    int* count = nullptr;  // per stream: the ghosts its lane found
    int* entry = nullptr;  // j | mask << kMaskShift; null: no list, every wall kernel walks
    int rows = 0, lanes = 1, perStream = 0;
    int streamStride = 0, slotStride = 0;  // entry k of stream s: entry[s * streamStride + k * slotStride]
    bool record = false;        // this pass records (the density pass at the evaluation state)
    // The predicted density over the lists (search.list_predicted_density): the passes at the
    // prediction read it too, and without a row they walk only the ghosts within the support at
    // xEval (set with or without storage).
    bool atPrediction = false;
    static constexpr int kMaskShift = 29;  // j < 2^29 (the list is off beyond: GhostList)
    static constexpr int kIndexMask = (1 << kMaskShift) - 1;

    // No storage (every kernel walks), with the prediction's rule of the solve.
    static GhostListView unstored(bool atPrediction) {
        GhostListView v;
        v.atPrediction = atPrediction;
        return v;
    }

    // Whether the wall kernel of `l` at the evaluation positions (atEval) or at others reads or
    // records it: rows past the room of the list (it grows with the selection's) walk.
    SPH_HOST_DEVICE bool holds(const Lanes& l) const {
        return entry && l.row >= 0 && l.row < rows && l.count == lanes;
    }
    SPH_HOST_DEVICE bool reads(const Lanes& l, bool atEval) const {
        return !record && holds(l) && (atEval || atPrediction);
    }
    SPH_HOST_DEVICE bool records(const Lanes& l, bool atEval) const { return record && atEval && holds(l); }
    // The stream of the row's lane `slot` (on CUDA the thread's own lane; lanes.h).
    SPH_HOST_DEVICE int stream(const Lanes& l, int slot) const {
        return l.row * lanes + (SPH_IS_GPU_CODE ? l.lane : slot);
    }
    SPH_HOST_DEVICE int& at(int stream, int k) const { return entry[stream * streamStride + k * slotStride]; }
};

// Owns the ghost list's storage on the simulation's backend. Its rows follow the room of the wall
// selection's buffer, which only grows (select.h), so the list is reallocated a few times a run.
// Layout: stream-major on the CPU (a thread reads its streams), slot-major on CUDA (a warp reads
// entry k of 32 consecutive streams in one transaction).
class GhostList {
public:
    explicit GhostList(Backend backend = Backend::Cpu);
    // Room for `rows` rows of `lanes` streams of `perStream` ghosts each.
    void reserve(int rows, int lanes, int perStream);
    GhostListView view(bool record, bool atPrediction);
    size_t bytes() const { return (m_count.size() + m_entry.size()) * sizeof(int); }
    int perStream() const { return m_perStream; }
    // The streams of the first `rows` rows (the last selection's count) whose ghosts did not fit
    // (their lanes walked).
    int overflowing(int rows) const;

private:
    Backend m_backend;
    int m_rows = 0, m_lanes = 1, m_perStream = 0;
    Buffer<int> m_count, m_entry;
};

// The terms with the ghost list of this solve (a copy; terms without ghosts are returned as they are).
template <class Terms>
Terms withGhostList(Terms t, const GhostListView& list) {
    if constexpr (requires { t.ghosts.list; }) t.ghosts.list = list;
    return t;
}

// Which walls the ghost fluid may meet, fixed when the kernels are compiled. ContainerBoxes: the
// scene's walls are container boxes only and the planes exact (no obstacle or mesh, no fitted
// planes), so the walk leaves out the obstacles' tangent planes and the test that an obstacle's
// image lies in solid. The sums are the same (those branches are never taken there); on the GPU
// the walk's kernels need about half the registers (the solid test inlines a mesh's exact
// distance into the loop over candidates: 85-105 registers against 47-64, `ptxas -v`).
enum class WallShapes { Any, ContainerBoxes };

template <WallShapes kShapes>
struct GhostFluidOf {
    static constexpr bool kAnyShapes = kShapes == WallShapes::Any;
    SurfaceList surfaces;
    GridView grid;                  // the fluid's, on xEval
    const Vec4* xEval = nullptr;
    // Per particle at xEval: the nearest surface's (grad phi, phi) (stored by the model's prepare
    // pass, SurfaceList::nearestPlaneAndObstacle, or in container boxes evaluated here), and the
    // nearest mesh or obstacle box within the support (its index; -(index + 2) when a container
    // face is nearer; -1: none; null in container boxes, where it is -1 everywhere).
    NearestPlanes plane;
    const int* obstacle = nullptr;
    const float* p = nullptr;
    float mass = 0, restDensity = 1000;
    Vec3 gravity;                   // of the hydrostatic continuation (y dropped in 2-D)
    CubicSpline kernel;
    bool flat = false;              // 2-D: normals without y
    // planes samples: per particle at xEval, the planes fitted to the boundary samples
    // (plane_fit.h) instead of the exact geometry's; null: the exact planes.
    const FittedPlanes* fitted = nullptr;
    GhostListView list;             // the wall particles' ghosts at xEval (none: every kernel walks)

    static GhostFluidOf make(const SurfaceList& surfaces, const GridView& grid, const FluidView& f,
                             const NearestPlanes& plane, const int* obstacle, float restDensity,
                             Vec3 gravity, const CubicSpline& kernel, bool flat) {
        return GhostFluidOf{surfaces, grid,        f.xEval, plane,  obstacle, f.p,
                            f.mass,   restDensity, gravity, kernel, flat, nullptr, GhostListView{}};
    }

    // The planes of the walls within the support of particle i at its evaluation point: the
    // faces of a container box, and the tangent plane of the nearest mesh or obstacle box within
    // the support — also where a container face is nearer (a particle in the corner between a
    // tank wall and an obstacle: without it, that particle had no obstacle ghosts at all).
    SPH_HOST_DEVICE WallPlanes planesNear(int i) const {
        WallPlanes w;
        if (noPlanesNear(i)) return w;
        if (kAnyShapes && fitted) {
            const FittedPlanes& f = fitted[i];
            for (int a = 0; a < f.count; ++a) {
                const Surface& S = surfaces.items[f.boundary[a]];  // one surface per boundary
                const Vec3 n = xyz(f.plane[a]);  // phi(x) = n.x - c: the foot of x lies at x - phi n
                const Vec3 foot = xyz(xEval[i]) - n * (dot(n, xyz(xEval[i])) - f.plane[a].w);
                w.addPlane(n, f.plane[a].w, S.velocityAt(foot), !(S.kind == 0 && S.inside));
            }
            return w;
        }
        const float far = kernel.supportRadius;
        const Vec3 xe = xyz(xEval[i]);
        for (int s = 0; s < surfaces.count; ++s) {
            const Surface& S = surfaces.items[s];
            if (S.kind == 0 && S.inside)
                S.forEachWallFace(xe, [&](float phi, Vec3 n) {
                    if (phi < far) w.add(n, xe, phi, S.velocityAt(xe - n * phi));
                });
        }
        if constexpr (!kAnyShapes) return w;  // obstacle[i] is -1 everywhere in container boxes
        const int o = obstacle[i];
        if (o != -1 && w.count < 3) {
            const int s = o >= 0 ? o : -o - 2;
            const Surface& S = surfaces.items[s];
            // The wall's velocity at the foot of xe on the plane (v + omega x r of a turning body).
            if (o >= 0) {
                const Vec4 pl = plane.at(i, xe);
                w.add(xyz(pl), xe, pl.w, S.velocityAt(xe - xyz(pl) * pl.w), true);
            } else {
                const Vec3 n = S.unitNormal(xe, 1e-3f * far, flat);
                const float phi = S.signedDistance(xe);
                w.add(n, xe, phi, S.velocityAt(xe - n * phi), true);
            }
        }
        return w;
    }
    // No plane of planesNear(i) can exist (no fitted plane, or the nearest surface beyond the
    // support): particle i has no ghosts, so every ghost sum of it is 0 (the wall selection's test).
    SPH_HOST_DEVICE bool noPlanesNear(int i) const {
        return kAnyShapes && fitted ? fitted[i].count == 0 : !plane.nearSurface(i);  // far: the support
    }
    // visit(ghost position, j, r2, planes, mask, slot) for every ghost of fluid particle j within
    // the support of x (particle i's position at `at`: xEval or the PCISPH prediction; candidates
    // from the evaluation-state grid around the image of i's evaluation point, or the ghosts the
    // list recorded there). j = i is included: the self-mirror is a first-layer particle's main
    // wall term. slot: the LaneSum slot the ghost's term adds into (lanes.h; 0 with one lane).
    template <class Visit>
    SPH_HOST_DEVICE void forEachGhost(int i, Vec3 x, const Vec4* at, Visit&& visit, Lanes lanes = {}) const {
        const WallPlanes w = planesNear(i);
        const Vec3 xe = xyz(xEval[i]);
        const int skew = w.skewPlanes();  // 0 in a box: every image is kept, as before
        // The ghost of j across `mask` at positions `pos`, if it lies within the support of xi.
        auto within = [&](const Vec4* pos, Vec3 xi, int j, int mask, Vec3& g, float& r2) {
            if (!imageOf(w, xyz(pos[j]), mask, skew, g)) return false;
            r2 = length2(xi - g);
            if (!(r2 < kernel.supportRadius2)) return false;
            // An image across the tangent plane of a mesh or an obstacle box must lie in solid:
            // near a convex edge the plane extends past the face, and an image there would lie
            // where real fluid is (counted twice: 15 % compression at the top edge of a step,
            // docs/method.md, "The ghost fluid"). A container face's images always lie outside.
            return !(kAnyShapes && (mask & w.obstacles) && !(surfaces.signedDistance(g) < 0.f));
        };
        auto ghost = [&](int j, int mask, int slot) {
            Vec3 g;
            float r2;
            if (!within(at, x, j, mask, g, r2)) return false;
            visit(g, j, r2, w, mask, slot);
            return true;
        };
        const bool atEval = at == xEval;
        const int slots = SPH_IS_GPU_CODE ? 1 : lanes.count;  // the LaneSum slots this thread adds into
        unsigned walking = slots >= 32 ? ~0u : (1u << slots) - 1u;  // bit s: slot s walks
        if (list.reads(lanes, atEval)) {
            for (int s = 0; s < slots; ++s) {
                const int stream = list.stream(lanes, s), n = list.count[stream];
                if (n > list.perStream) continue;  // not stored: this lane walks
                walking &= ~(1u << s);
                for (int k = 0; k < n; ++k) {
                    const unsigned e = static_cast<unsigned>(list.at(stream, k));  // masks 4-7 set the top bit
                    ghost(static_cast<int>(e & GhostListView::kIndexMask),
                          static_cast<int>(e >> GhostListView::kMaskShift), s);
                }
            }
            if (!walking) return;
        }
        // With the predicted density over the lists, the ghosts at the prediction are those
        // within the support at xEval (the ones the list holds) wherever they are found: a walk
        // gives what a read gives, whichever rows the scheduling gave the list.
        const bool evalGhostsOnly = !atEval && list.atPrediction;
        const bool recording = list.records(lanes, atEval);
        int found[SPH_IS_GPU_CODE ? 1 : kMaxLanes];
        if (recording)
            for (int s = 0; s < slots; ++s) found[s] = 0;
        for (int mask = 1; mask < (1 << w.count); ++mask) {
            if (!w.orthogonal(mask)) continue;
            grid.forEachCandidateRange(w.reflect(xe, mask), [&](int b, int e) {
                for (int j = lanes.first(b); j < e; j += lanes.step()) {
                    const int slot = lanes.slot(j, b);
                    if (!((walking >> slot) & 1u)) continue;
                    if (evalGhostsOnly) {
                        Vec3 g;
                        float r2;
                        if (!within(xEval, xe, j, mask, g, r2)) continue;
                    }
                    if (!ghost(j, mask, slot) || !recording) continue;
                    const int k = found[slot]++;
                    if (k < list.perStream)
                        list.at(list.stream(lanes, slot), k) =
                            static_cast<int>(static_cast<unsigned>(j) | (static_cast<unsigned>(mask) << GhostListView::kMaskShift));
                }
            });
        }
        if (recording)
            for (int s = 0; s < slots; ++s) list.count[list.stream(lanes, s)] = found[s];
    }
    // The ghosts' share of the density sum: sum_G m W_iG.
    SPH_HOST_DEVICE float density(int i, Vec3 x, const Vec4* at, Lanes lanes = {}) const {
        LaneSum<float> sum(lanes);
        forEachGhost(
            i, x, at,
            [&](Vec3, int, float r2, const WallPlanes&, int, int slot) {
                sum.at(slot) += kernel.W(sqrtf(r2));
            },
            lanes);
        return mass * sum.total();
    }
    // The symmetric pressure term over the ghosts: a ghost of j carries rho_j (rho0 where the
    // solver divides by rho0, PCISPH) and the hydrostatic continuation of p_j to its position,
    // p_G = p_j + rho0 g.(x_G - x_j).
    SPH_HOST_DEVICE Vec3 pressureAccel(int i, Vec3 x, float pi, float rhoi, const float* dens,
                                       Lanes lanes = {}) const {
        LaneSum<Vec3> a(lanes);
        const float fi = pi / (rhoi * rhoi);
        forEachGhost(
            i, x, xEval,
            [&](Vec3 g, int j, float r2, const WallPlanes&, int, int slot) {
                const float rhoj = dens ? dens[j] : restDensity;
                const float pg = p[j] + restDensity * dot(gravity, g - xyz(xEval[j]));
                a.at(slot) -= kernel.gradW(x - g, sqrtf(r2)) * (mass * (fi + pg / (rhoj * rhoj)));
            },
            lanes);
        return a.total();
    }
};

using GhostFluid = GhostFluidOf<WallShapes::Any>;

}  // namespace orilla
