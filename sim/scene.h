// SceneDesc: everything a scene file (docs/scene-format.md) says, with the defaults a scene may
// omit. Plain structs, no JSON: the loader (scene_loader.cpp) and the parameter table (params.h) are
// the only code that knows the file format, so kernels can include this header.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/core/vec.h"

namespace orilla {

struct Box {
    Vec3 min, max;
};

struct FluidParams {
    float spacing = 0.02f;        // s = 2 R_f [m]
    float restDensity = 1000.f;   // rho0 [kg/m^3]
    float supportFactor = 2.4f;   // support radius = supportFactor * spacing
    Vec3 gravity{0.f, 0.f, -9.81f};
    std::string viscosity = "artificial";  // artificial (Monaghan) | xsph | none
    float viscosityAlpha = 0.02f;          // Monaghan alpha
    float xsphEpsilon = 0.05f;             // XSPH velocity-smoothing factor
    float referenceHeight = 0.f;           // H for c0 and the CFL floor; 0 = fluid column height
};

struct SolverParams {
    std::string type = "pcisph";  // pcisph | wcsph
    float eta = 0.01f;            // PCISPH target: mean positive density error / rho0
    int minIterations = 3;
    int maxIterations = 100;
    float relaxation = 0.5f;      // PCISPH: p += relaxation * delta * error (docs/method.md)
    float soundSpeed = 0.f;       // c0 [m/s]; 0 = 10 sqrt(2 g H)
    float gamma = 7.f;            // Tait exponent
    bool clampNegativePressure = true;
};

// Neighbour search (sim/grid.h). Defaults: the fastest on the 2-core CPU (docs/BENCHMARKS.md).
struct SearchParams {
    // auto | support (27 cells) | half_support (125) | double_support (8). auto: the fastest
    // measured, half_support on the CPU and on CUDA (docs/BENCHMARKS.md).
    std::string cellSize = "auto";
    bool prune = false;       // skip the cells beyond the support ([PC17]'s pruned walk)
};

struct IntegratorParams {
    std::string type = "symplectic_euler";  // symplectic_euler | modak_sotelino
    float beta0 = 1.f, beta1 = 0.757f, beta2 = 1.101f;
};

struct TimeParams {
    std::string step = "cfl";  // fixed | cfl
    float dt = 1e-3f;          // the fixed step, or the largest step in cfl mode [s]
    float cfl = 0.4f;          // factor of the CFL limit
    double duration = 1.0;     // simulated time [s]
    // Step rejection (docs/method.md, "Step rejection"): a step whose pressure solve did not
    // converge, whose density error exploded or whose end velocity breaks the CFL or speed guard
    // is redone at half the step, up to maxRejections times; the step then grows back by
    // `growth` per accepted step. auto: on for cfl steps, off for fixed ones (a fixed step is a
    // measurement at that step).
    std::string rejection = "auto";  // auto | on | off
    int maxRejections = 6;           // the smallest step is dt / 2^maxRejections
    float cflMax = 1.f;              // guard: max |v_{n+1}| dt / h_M
    float maxDensityError = 0.3f;    // guard: max (rho / rho0 - 1) of the solve
    float growth = 1.25f;            // step-scale growth per accepted step after a rejection
};

// Optional damped settling phase (hydrostatic tanks): v <- v exp(-dt / timeScale) while t < until.
struct DampingParams {
    double until = 0.0;
    double timeScale = 0.05;
};

// Oger 2006 ghost particles (docs/baselines.md, "Oger 2006").
struct Oger2006Params {
    std::string slip = "free_slip";  // | no_slip: the ghosts' tangential velocity
    float alpha = 0.02f;             // Monaghan alpha of the ghost pairs
    bool hydrostatic = true;         // p_G = p_j + rho0 g.(x_G - x_j) (off: p_G = p_j)
    std::string planes = "exact";    // | samples: the mirror planes from the exact geometry or fitted to the samples
};

// Becker 2009 direct forcing (docs/baselines.md, "Becker 2009").
struct Becker2009Params {
    std::string density = "kernel_fraction";  // | shepard (as published): the near-wall density
    float restitution = 0.f;  // eps: the approaching normal velocity becomes -eps v_n
    float slip = 1.f;         // c_slip: the tangential velocity becomes c_slip v_t (1 = free slip)
    int maxIterations = 2;    // detection passes of the predictor-corrector
    bool solverContact = true;  // the PCISPH prediction holds particles at contact
    std::string planes = "exact";  // | samples: the contact planes from the exact geometry or fitted to the samples
};

struct Akinci2012Params {
    float viscosity = 0.f;  // boundary friction sigma (0 = free slip)
    std::string pressure = "single";  // single (p_i/rho_i^2, as Akinci et al. 2012 print it) | mirrored (2 p_i/rho_i^2)
};

// The switches of the Perea-Cordero contour-particle method (docs/scene-format.md,
// "boundary.perea_cordero"; docs/method.md gives each reading and its measurements). Defaults: the
// stable reading.
struct PereaCorderoParams {
    std::string interactionTest = "contact_within_step";  // | theta_only (paper-literal)
    float thetaContact = 0.f;       // cos of the widest approach angle of the contact test
    float thetaMin = 0.866f;        // cos 30 deg: theta_only, K'_i and the corner passes
    float delta = 0.05f;            // contact thickness [R_f]; lambda = R_f + R_c + delta
    float contactBand = 0.5f;       // [R_f] beyond lambda: the contact layer (tangential condition)
    std::string slipForm = "mean_normal";  // | per_k | as_printed (eq. 8)
    std::string slipSet = "all";           // | interacting (K'_i)
    std::string velocityEstimate = "free";  // | shepard | as_printed (eq. 6)
    std::optional<float> alpha;     // unset = "robin" (eqs. 10-15); a number = constant alpha
    float alphaMax = 1.f;
    std::optional<float> beta;      // unset = each boundary's beta
    std::string positionForm = "contact_projection";  // | advance_rate (eqs. 16-17) | off
    std::string contactSurface = "exact";  // | samples: what the contact projection keeps lambda from
    bool eq20Dt = true;             // eq. 20 with the 1/dt it drops as printed
    std::string eq20Form = "along_gradient";  // | magnitude (printed): which part of dv P' produces
    std::string pressureRestriction = "off";  // | neighbours | increment | replace
    std::string collisionRadius = "body";     // R_c + delta | lambda
    std::string densityRestriction = "output_only";  // | carry | off
    bool collisionPass = true;      // Algorithm 3
    int cornerPasses = 3;           // normal removals per step (1 = no corner passes)
    // Near-wall treatment (docs/method.md, "Near-wall density"): our correction of the paper, chosen
    // by measurement (the wall's share of the kernel in the density, its pressure force, the
    // prediction at contact, the contact layer); paper_literal and `none` keep the paper's.
    std::string wallDensity = "ghost";  // | kernel_fraction | calibrated_fraction | renormalise | sample_volume | none
    bool solverContact = true;         // the PCISPH prediction keeps particles at contact
    std::string wallForce = "ghost";  // | hydrostatic | mirrored | none: the wall region's pressure force
    float wallForceRamp = 0.f;         // [dp] beyond contact over which the wall force fades in
};

struct BoundaryMethodParams {
    std::string method = "akinci2012";
    std::string reading = "default";
    float spacing = 1.9f;       // sample spacing in units of R_f (the paper's printed 1.9 R_f)
    float radiusFactor = 2.f;   // R_c / R_f
    std::optional<float> sampleOffset;  // [R_f] behind the surface; unset = the method's default
    Akinci2012Params akinci2012;
    Oger2006Params oger2006;
    Becker2009Params becker2009;
    PereaCorderoParams pereaCordero;
};

struct BoundaryCondition {
    std::string type = "dirichlet";  // dirichlet | neumann | robin
    float gamma = 0.f, sigma = 1.f, value = 0.f;
};

// Mesh boundaries and fluid blocks (docs/meshes.md): scale, then rotation (degrees about x, then
// y, then z), then translation, applied to the file's coordinates.
struct MeshTransform {
    Vec3 scale{1.f, 1.f, 1.f};
    Vec3 rotation;
    Vec3 translation;
};

struct BoundaryDesc {
    std::string name;
    std::string type = "box";
    Box box;
    std::string orientation = "inside";  // inside: fluid within (container); outside: obstacle
    std::vector<std::string> faces{"-x", "+x", "-y", "+y", "-z", "+z"};
    BoundaryCondition bc;
    float beta = 1.f;  // tangential factor (1 free slip, 0 no slip)
    Vec3 velocity;     // rigid velocity of the surface [m/s]
    // type "mesh": the file (resolved against the scene's folder by the loader, which also sets
    // `box` to the transformed bounding box), its transform, and the sides that are walls:
    // auto (two for an open mesh, one for a closed one) | one | two (an open sheet: offset 0).
    std::string mesh;
    MeshTransform transform;
    std::string sides = "auto";
};

struct FluidBlock {
    Box box;
    Vec3 velocity;
    std::string mesh;  // fill a closed mesh instead of the box (the loader sets `box` to its bounds)
    MeshTransform transform;
};

struct ProbeDesc {
    std::string name;
    // pressure | height | surge_front | wall_pressure | wall_profile (sim/probes.h)
    std::string type;
    Vec3 position;     // pressure: the point; height: x, y of the vertical line; wall_*: a wall point
    float origin = 0.f;    // surge_front: x of the back wall (front = x_max - origin)
    float floor = 0.f;     // surge_front: z of the floor
    Vec3 normal;           // wall_*: the wall's normal into the fluid; zero = from the surface
    float halfWidth = 0.f; // wall_profile: lateral half-width of the patch [m] (required)
    float depth = 0.f;     // wall_profile: how far from the wall [m]; 0 = 8 spacings
};

struct CameraDesc {
    Vec3 target{0.5f, 0.5f, 0.25f};
    float distance = 2.5f, azimuth = -60.f, elevation = 25.f, fov = 40.f;  // degrees
};

struct OutputDesc {
    double snapshotEvery = 0.0;  // [s] of simulated time; 0 = only at the end
    double probeInterval = 0.0;  // [s]; 0 = every step
    double profileInterval = 0.1;  // [s] between rows of profiles.csv (wall_profile probes)
    int fps = 30;
    int width = 1280, height = 720;
    std::string color = "velocity";
};

struct RunLimits {
    double maxLostFraction = 0.01;  // more particles than this outside the domain = diverged
    double maxSpeedFactor = 1.0;    // a particle faster than this times c0 = diverged
};

struct SceneDesc {
    int version = 1;
    std::string name;
    std::string description;
    int dimension = 3;
    std::optional<Box> domain;
    FluidParams fluid;
    SolverParams solver;
    SearchParams search;
    IntegratorParams integrator;
    TimeParams time;
    DampingParams damping;
    BoundaryMethodParams boundary;
    std::vector<FluidBlock> fluidBlocks;
    std::vector<BoundaryDesc> boundaries;
    std::vector<ProbeDesc> probes;
    CameraDesc camera;
    OutputDesc output;
    RunLimits limits;

    std::string sourcePath;  // the file it was read from (messages)
};

// The gravity the solvers apply: in 2-D (the x-z plane) without its y component.
inline Vec3 gravityOf(const SceneDesc& s) {
    return s.dimension == 2 ? Vec3{s.fluid.gravity.x, 0.f, s.fluid.gravity.z} : s.fluid.gravity;
}

constexpr int kSceneVersion = 1;

}  // namespace orilla
