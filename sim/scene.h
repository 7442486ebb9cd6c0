// SceneDesc: everything a scene file (docs/scene-format.md) says, with the defaults a scene may
// omit. Plain structs, no JSON: the loader (scene_loader.cpp) and the parameter table (params.h) are
// the only code that knows the file format, so kernels can include this header.
//
// Every choice is an `enum class`, its names (the strings of the scene files) listed once right
// after it (EnumNames, sim/core/enum_names.h): the parameter table reads and writes them through
// that list, and the code compares enums, so a misspelt choice is an error, never a default.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/core/enum_names.h"
#include "sim/core/vec.h"

namespace orilla {

struct Box {
    Vec3 min, max;
};

enum class Viscosity : int { Artificial, Xsph, None };
template <>
struct EnumNames<Viscosity> {
    using enum Viscosity;
    static constexpr EnumName<Viscosity> list[] = {
        {Artificial, "artificial"}, {Xsph, "xsph"}, {None, "none"}};
};

struct FluidParams {
    float spacing = 0.02f;        // s = 2 R_f [m]
    float restDensity = 1000.f;   // rho0 [kg/m^3]
    float supportFactor = 2.4f;   // support radius = supportFactor * spacing
    Vec3 gravity{0.f, 0.f, -9.81f};
    Viscosity viscosity = Viscosity::Artificial;  // artificial: Monaghan's
    float viscosityAlpha = 0.02f;                 // Monaghan alpha
    float xsphEpsilon = 0.05f;                    // XSPH velocity-smoothing factor
    float referenceHeight = 0.f;                  // H for c0 and the CFL floor; 0 = fluid column height
};

enum class SolverType : int { Pcisph, Wcsph };
template <>
struct EnumNames<SolverType> {
    using enum SolverType;
    static constexpr EnumName<SolverType> list[] = {{Pcisph, "pcisph"}, {Wcsph, "wcsph"}};
};

struct SolverParams {
    SolverType type = SolverType::Pcisph;
    float eta = 0.01f;            // PCISPH target: mean positive density error / rho0
    int minIterations = 3;
    int maxIterations = 100;
    float relaxation = 0.5f;      // PCISPH: p += relaxation * delta * error (docs/method.md)
    float soundSpeed = 0.f;       // c0 [m/s]; 0 = 10 sqrt(2 g H)
    float gamma = 7.f;            // Tait exponent
    bool clampNegativePressure = true;
};

// A switch whose default depends on the rest of the scene.
enum class AutoOnOff : int { Auto, On, Off };
template <>
struct EnumNames<AutoOnOff> {
    using enum AutoOnOff;
    static constexpr EnumName<AutoOnOff> list[] = {{Auto, "auto"}, {On, "on"}, {Off, "off"}};
};

// The grid cell edge of the neighbour search: support (27 cells) | half_support (125) |
// double_support (8) | auto: the fastest measured, half_support on the CPU and on CUDA
// (docs/BENCHMARKS.md). cellSizeOf (simulation.h) maps it to GridGeometry::CellSize.
enum class SearchCellSize : int { Auto, Support, HalfSupport, DoubleSupport };
template <>
struct EnumNames<SearchCellSize> {
    using enum SearchCellSize;
    static constexpr EnumName<SearchCellSize> list[] = {{Auto, "auto"},
                                                        {Support, "support"},
                                                        {HalfSupport, "half_support"},
                                                        {DoubleSupport, "double_support"}};
};

// Neighbour search (sim/grid.h). Defaults: the fastest on the 2-core CPU (docs/BENCHMARKS.md).
struct SearchParams {
    SearchCellSize cellSize = SearchCellSize::Auto;
    // The boundary samples' grid has cells of its own (boundaryCellSizeOf in sim/simulation.h):
    // auto takes cells of the support: an eighth of the half-support table's memory (12 B a fluid
    // particle at 100k), and faster wall kernels on an H100 (docs/BENCHMARKS.md, "The boundary's
    // own cells").
    SearchCellSize boundaryCellSize = SearchCellSize::Auto;
    bool prune = false;       // skip the cells beyond the support ([PC17]'s pruned walk)
    // The density pass records the neighbours for the step's later passes (sim/neighbor_list.h);
    // auto: on while it fits neighbourListBudget() (2 GiB on the CPU, a quarter of the card's free memory on
    // CUDA).
    AutoOnOff neighbourList = AutoOnOff::Auto;
    float listHeadroom = 1.3f;  // slots per particle / lattice points within the support
    // The list also stores each pair's kernel-gradient factor (4 B a slot) for the passes that
    // read it; off: they compute it from the pair's distance, the same float, and the list takes
    // half the memory. auto: storesListGradients() in sim/simulation.h.
    AutoOnOff listGradients = AutoOnOff::Auto;
    // PCISPH's predicted density sums over the list's pairs instead of walking the grid, as
    // SPlisHSPlasH's PCISPH does (not bit for bit the walk's: a pair that enters the support
    // within the step is dropped; docs/method.md, "Neighbour lists"). auto:
    // usesListPredictedDensity() in sim/simulation.h.
    AutoOnOff listPredictedDensity = AutoOnOff::Auto;
    // The models' wall kernels run over the particles with a wall term only (sim/core/select.h);
    // auto: wantsWallSelection() in sim/simulation.h.
    AutoOnOff wallSelection = AutoOnOff::Auto;
    // The lanes that share a particle's walk in the models' wall kernels (sim/core/lanes.h; a
    // power of two up to 32): threads on CUDA; the CPU sums in the same order, so both backends
    // keep the same sums. 0: auto, resolvedWallLanes() in sim/simulation.h.
    int wallLanes = 0;
};

enum class IntegratorType : int { SymplecticEuler, ModakSotelino };
template <>
struct EnumNames<IntegratorType> {
    using enum IntegratorType;
    static constexpr EnumName<IntegratorType> list[] = {{SymplecticEuler, "symplectic_euler"},
                                                        {ModakSotelino, "modak_sotelino"}};
};

struct IntegratorParams {
    IntegratorType type = IntegratorType::SymplecticEuler;
    float beta0 = 1.f, beta1 = 0.757f, beta2 = 1.101f;
};

enum class TimeStep : int { Fixed, Cfl };
template <>
struct EnumNames<TimeStep> {
    using enum TimeStep;
    static constexpr EnumName<TimeStep> list[] = {{Fixed, "fixed"}, {Cfl, "cfl"}};
};

struct TimeParams {
    TimeStep step = TimeStep::Cfl;
    float dt = 1e-3f;          // the fixed step, or the largest step in cfl mode [s]
    float cfl = 0.4f;          // factor of the CFL limit
    double duration = 1.0;     // simulated time [s]
    // Step rejection (docs/method.md, "Step rejection"): a step whose pressure solve did not
    // converge, whose density error exploded or whose end velocity breaks the CFL or speed guard
    // is redone at half the step, up to maxRejections times; the step then grows back by
    // `growth` per accepted step. auto: on for cfl steps, off for fixed ones (a fixed step is a
    // measurement at that step).
    AutoOnOff rejection = AutoOnOff::Auto;
    int maxRejections = 6;           // the smallest step is dt / 2^maxRejections
    float cflMax = 1.f;              // guard: max |v_{n+1}| dt / h_M
    float maxDensityError = 0.3f;    // guard: max (rho / rho0 - 1) of the solve
    float unconvergedTolerance = 1.f;  // guard: an unconverged PCISPH solve fails above this x eta
    float growth = 1.25f;            // step-scale growth per accepted step after a rejection
    // PCISPH's hydrostatic bound (Simulation::chooseDt; docs/method.md, "The PCISPH step"): the
    // compression, in units of eta, that the deepest particle of a column of the reference height
    // may need for the solve to hold the column at its minimum iterations; 0 = no bound.
    float hydrostaticCompression = 1.f;
};

// Optional damped settling phase (hydrostatic tanks): v <- v exp(-dt / timeScale) while t < until.
struct DampingParams {
    double until = 0.0;
    double timeScale = 0.05;
};

// Where a model takes the walls from: the exact geometry, or the boundary samples (planes fitted
// to them, or the spheres around them).
enum class WallGeometry : int { Exact, Samples };
template <>
struct EnumNames<WallGeometry> {
    using enum WallGeometry;
    static constexpr EnumName<WallGeometry> list[] = {{Exact, "exact"}, {Samples, "samples"}};
};

enum class GhostSlip : int { FreeSlip, NoSlip };
template <>
struct EnumNames<GhostSlip> {
    using enum GhostSlip;
    static constexpr EnumName<GhostSlip> list[] = {{FreeSlip, "free_slip"}, {NoSlip, "no_slip"}};
};

// Oger 2006 ghost particles (docs/baselines.md, "Oger 2006").
struct Oger2006Params {
    GhostSlip slip = GhostSlip::FreeSlip;  // | no_slip: the ghosts' tangential velocity
    float alpha = 0.02f;                   // Monaghan alpha of the ghost pairs
    bool hydrostatic = true;               // p_G = p_j + rho0 g.(x_G - x_j) (off: p_G = p_j)
    // exact | samples: the mirror planes from the exact geometry or fitted to the samples
    WallGeometry planes = WallGeometry::Exact;
};

// Becker 2009's near-wall density (becker2009.h): the fluid sum over the kernel's fluid fraction,
// or the published Shepard form.
enum class BeckerDensity : int { KernelFraction, Shepard };
template <>
struct EnumNames<BeckerDensity> {
    using enum BeckerDensity;
    static constexpr EnumName<BeckerDensity> list[] = {{KernelFraction, "kernel_fraction"},
                                                       {Shepard, "shepard"}};
};

// Becker 2009 direct forcing (docs/baselines.md, "Becker 2009").
struct Becker2009Params {
    BeckerDensity density = BeckerDensity::KernelFraction;  // | shepard (as published): the near-wall density
    float restitution = 0.f;  // eps: the approaching normal velocity becomes -eps v_n
    float slip = 1.f;         // c_slip: the tangential velocity becomes c_slip v_t (1 = free slip)
    int maxIterations = 2;    // detection passes of the predictor-corrector
    bool solverContact = true;  // the PCISPH prediction holds particles at contact
    // exact | samples: the contact planes from the exact geometry or fitted to the samples
    WallGeometry planes = WallGeometry::Exact;
};

enum class AkinciPressure : int { Single, Mirrored };
template <>
struct EnumNames<AkinciPressure> {
    using enum AkinciPressure;
    static constexpr EnumName<AkinciPressure> list[] = {{Single, "single"}, {Mirrored, "mirrored"}};
};

struct Akinci2012Params {
    float viscosity = 0.f;  // boundary friction sigma (0 = free slip)
    // single (p_i/rho_i^2, as Akinci et al. 2012 print it) | mirrored (2 p_i/rho_i^2)
    AkinciPressure pressure = AkinciPressure::Single;
};

// The choices of the Perea-Cordero switches below (perea_cordero.h uses them in its kernels).
enum class InteractionTest : int { ContactWithinStep, ThetaOnly };
template <>
struct EnumNames<InteractionTest> {
    using enum InteractionTest;
    static constexpr EnumName<InteractionTest> list[] = {{ContactWithinStep, "contact_within_step"},
                                                         {ThetaOnly, "theta_only"}};
};

enum class SlipForm : int { MeanNormal, PerK, AsPrinted };
template <>
struct EnumNames<SlipForm> {
    using enum SlipForm;
    static constexpr EnumName<SlipForm> list[] = {
        {MeanNormal, "mean_normal"}, {PerK, "per_k"}, {AsPrinted, "as_printed"}};
};

enum class SlipSet : int { All, Interacting };
template <>
struct EnumNames<SlipSet> {
    using enum SlipSet;
    static constexpr EnumName<SlipSet> list[] = {{All, "all"}, {Interacting, "interacting"}};
};

enum class VelocityEstimate : int { Free, Shepard, AsPrinted };
template <>
struct EnumNames<VelocityEstimate> {
    using enum VelocityEstimate;
    static constexpr EnumName<VelocityEstimate> list[] = {
        {Free, "free"}, {Shepard, "shepard"}, {AsPrinted, "as_printed"}};
};

enum class PositionForm : int { ContactProjection, AdvanceRate, Off };
template <>
struct EnumNames<PositionForm> {
    using enum PositionForm;
    static constexpr EnumName<PositionForm> list[] = {
        {ContactProjection, "contact_projection"}, {AdvanceRate, "advance_rate"}, {Off, "off"}};
};

enum class Eq20Form : int { AlongGradient, Magnitude };
template <>
struct EnumNames<Eq20Form> {
    using enum Eq20Form;
    static constexpr EnumName<Eq20Form> list[] = {{AlongGradient, "along_gradient"},
                                                  {Magnitude, "magnitude"}};
};

// The consumer of a wall's P' (eq. 20) in the next step's pressure solve; also the solver's side
// of it (WallCoupling::pressure, boundary_model.h).
enum class PressureConsumer : int { Off, Neighbours, Increment, Replace };
template <>
struct EnumNames<PressureConsumer> {
    using enum PressureConsumer;
    static constexpr EnumName<PressureConsumer> list[] = {
        {Off, "off"}, {Neighbours, "neighbours"}, {Increment, "increment"}, {Replace, "replace"}};
};

enum class CollisionRadius : int { Body, Lambda };
template <>
struct EnumNames<CollisionRadius> {
    using enum CollisionRadius;
    static constexpr EnumName<CollisionRadius> list[] = {{Body, "body"}, {Lambda, "lambda"}};
};

enum class DensityConsumer : int { OutputOnly, Carry, Off };
template <>
struct EnumNames<DensityConsumer> {
    using enum DensityConsumer;
    static constexpr EnumName<DensityConsumer> list[] = {
        {OutputOnly, "output_only"}, {Carry, "carry"}, {Off, "off"}};
};

// The near-wall density treatment (docs/method.md, "Near-wall density"): the paper's samples
// enter no fluid sum ("no es necesario utilizar [la densidad del contorno] en nuestra propuesta",
// paper §4), so a particle next to a wall misses the wall's share of its kernel and the solver
// packs the first layer against the wall until the truncated sum reaches rho0 (measured: a film
// of 1.6 rows, an empty strip behind it; docs/method.md). Our correction gives the wall that share back in the
// density only; the wall still acts on velocities and positions through the restriction alone.
enum class WallDensity : int {
    None,            // the paper: fluid sum only
    KernelFraction,  // rho = sum_j m W_ij + rho0 (1 - gamma), gamma from the exact geometry
    CalibratedFraction,  // the same with the lattice calibration of WallFraction
    Renormalise,     // rho = sum_j m W_ij / gamma
    SampleVolume,    // rho = sum_j m W_ij + rho0 sum_k V_k W_ik over the contour samples
    Ghost,           // rho = sum_j m W_ij + sum_g m W_ig over the fluid mirrored across the walls
};
template <>
struct EnumNames<WallDensity> {
    using enum WallDensity;
    static constexpr EnumName<WallDensity> list[] = {
        {KernelFraction, "kernel_fraction"}, {CalibratedFraction, "calibrated_fraction"},
        {Renormalise, "renormalise"},        {SampleVolume, "sample_volume"},
        {Ghost, "ghost"},                    {None, "none"}};
};

// The pressure force of the wall's share of the kernel (PereaCorderoTerms::pressureAccel).
enum class WallForce : int { None, Mirrored, Hydrostatic, Ghost };
template <>
struct EnumNames<WallForce> {
    using enum WallForce;
    static constexpr EnumName<WallForce> list[] = {
        {None, "none"}, {Mirrored, "mirrored"}, {Hydrostatic, "hydrostatic"}, {Ghost, "ghost"}};
};

// The switches of the Perea-Cordero contour-particle method (docs/scene-format.md,
// "boundary.perea_cordero"; docs/method.md gives each reading and its measurements). Defaults: the
// stable reading.
struct PereaCorderoParams {
    InteractionTest interactionTest = InteractionTest::ContactWithinStep;  // | theta_only (paper-literal)
    float thetaContact = 0.f;       // cos of the widest approach angle of the contact test
    float thetaMin = 0.866f;        // cos 30 deg: theta_only, K'_i and the corner passes
    float delta = 0.05f;            // contact thickness [R_f]; lambda = R_f + R_c + delta
    float contactBand = 0.5f;       // [R_f] beyond lambda: the contact layer (tangential condition)
    SlipForm slipForm = SlipForm::MeanNormal;  // | per_k | as_printed (eq. 8)
    SlipSet slipSet = SlipSet::All;            // | interacting (K'_i)
    VelocityEstimate velocityEstimate = VelocityEstimate::Free;  // | shepard | as_printed (eq. 6)
    std::optional<float> alpha;     // unset = "robin" (eqs. 10-15); a number = constant alpha
    float alphaMax = 1.f;
    std::optional<float> beta;      // unset = each boundary's beta
    PositionForm positionForm = PositionForm::ContactProjection;  // | advance_rate (eqs. 16-17) | off
    WallGeometry contactSurface = WallGeometry::Exact;  // | samples: what contact keeps lambda from
    bool eq20Dt = true;             // eq. 20 with the 1/dt it drops as printed
    Eq20Form eq20Form = Eq20Form::AlongGradient;  // | magnitude (printed): which part of dv P' produces
    PressureConsumer pressureRestriction = PressureConsumer::Off;  // | neighbours | increment | replace
    CollisionRadius collisionRadius = CollisionRadius::Body;       // R_c + delta | lambda
    DensityConsumer densityRestriction = DensityConsumer::OutputOnly;  // | carry | off
    bool collisionPass = true;      // Algorithm 3
    int cornerPasses = 3;           // normal removals per step (1 = no corner passes)
    // Near-wall treatment (docs/method.md, "Near-wall density"): our correction of the paper, chosen
    // by measurement (the wall's share of the kernel in the density, its pressure force, the
    // prediction at contact, the contact layer); paper_literal and `none` keep the paper's.
    WallDensity wallDensity = WallDensity::Ghost;
    bool solverContact = true;         // the PCISPH prediction keeps particles at contact
    WallForce wallForce = WallForce::Ghost;   // the wall region's pressure force
    float wallForceRamp = 0.f;         // [dp] beyond contact over which the wall force fades in
};

enum class BoundaryMethod : int { Akinci2012, PereaCordero, Oger2006, Becker2009 };
template <>
struct EnumNames<BoundaryMethod> {
    using enum BoundaryMethod;
    static constexpr EnumName<BoundaryMethod> list[] = {{Akinci2012, "akinci2012"},
                                                        {PereaCordero, "perea_cordero"},
                                                        {Oger2006, "oger2006"},
                                                        {Becker2009, "becker2009"}};
};

// A reading of a method's paper: default (ours, docs/method.md) or paper_literal (perea_cordero:
// the switches as printed, applyPaperLiteralReading).
enum class Reading : int { Default, PaperLiteral };
template <>
struct EnumNames<Reading> {
    using enum Reading;
    static constexpr EnumName<Reading> list[] = {{Default, "default"}, {PaperLiteral, "paper_literal"}};
};

struct BoundaryMethodParams {
    BoundaryMethod method = BoundaryMethod::Akinci2012;
    Reading reading = Reading::Default;
    float spacing = 1.9f;       // sample spacing in units of R_f (the paper's printed 1.9 R_f)
    float radiusFactor = 2.f;   // R_c / R_f
    std::optional<float> sampleOffset;  // [R_f] behind the surface; unset = the method's default
    Akinci2012Params akinci2012;
    Oger2006Params oger2006;
    Becker2009Params becker2009;
    PereaCorderoParams pereaCordero;
};

enum class ConditionType : int { Dirichlet, Neumann, Robin };
template <>
struct EnumNames<ConditionType> {
    using enum ConditionType;
    static constexpr EnumName<ConditionType> list[] = {
        {Dirichlet, "dirichlet"}, {Neumann, "neumann"}, {Robin, "robin"}};
};

struct BoundaryCondition {
    ConditionType type = ConditionType::Dirichlet;
    float gamma = 0.f, sigma = 1.f, value = 0.f;
};

// Mesh boundaries and fluid blocks (docs/meshes.md): scale, then rotation (degrees about x, then
// y, then z), then translation, applied to the file's coordinates.
struct MeshTransform {
    Vec3 scale{1.f, 1.f, 1.f};
    Vec3 rotation;
    Vec3 translation;
};

enum class BoundaryShape : int { Box, Mesh };
template <>
struct EnumNames<BoundaryShape> {
    using enum BoundaryShape;
    static constexpr EnumName<BoundaryShape> list[] = {{Box, "box"}, {Mesh, "mesh"}};
};

enum class Orientation : int { Inside, Outside };
template <>
struct EnumNames<Orientation> {
    using enum Orientation;
    static constexpr EnumName<Orientation> list[] = {{Inside, "inside"}, {Outside, "outside"}};
};

// The sides of a mesh that are walls: auto (two for an open mesh, one for a closed one) | one |
// two (an open sheet: offset 0).
enum class MeshSides : int { Auto, One, Two };
template <>
struct EnumNames<MeshSides> {
    using enum MeshSides;
    static constexpr EnumName<MeshSides> list[] = {{Auto, "auto"}, {One, "one"}, {Two, "two"}};
};

// A boundary's prescribed motion (docs/bodies.md). constant: the boundary's `velocity` and
// `angular_velocity` about the pivot, integrated step by step (the interactive hand sets the
// velocity); sinusoidal and keyframes: a pose given as a function of time, so a run and its resume
// put the boundary at the same place.
enum class MotionType : int { Constant, Sinusoidal, Keyframes };
template <>
struct EnumNames<MotionType> {
    using enum MotionType;
    static constexpr EnumName<MotionType> list[] = {
        {Constant, "constant"}, {Sinusoidal, "sinusoidal"}, {Keyframes, "keyframes"}};
};

// One keyframe: at `time` the boundary is displaced by `position` from its scene pose and turned
// by `angle` degrees about motion.rotation_axis through the pivot.
struct Keyframe {
    double time = 0;
    Vec3 position;
    float angle = 0;
};

struct MotionDesc {
    MotionType type = MotionType::Constant;
    Vec3 angularVelocity;            // constant: [rad/s] about the pivot
    std::optional<Vec3> pivot;       // unset: the centre of the box or of the mesh's bounds
    // sinusoidal: d(t) = amplitude sin(2 pi f t + phase) along `axis`, and
    // theta(t) = angle_amplitude sin(2 pi f t + phase) about rotation_axis through the pivot.
    float amplitude = 0;             // [m]
    Vec3 axis{1.f, 0.f, 0.f};
    float frequency = 0;             // [Hz]
    float phase = 0;                 // [rad]
    float angleAmplitude = 0;        // [deg]
    Vec3 rotationAxis{0.f, 1.f, 0.f};  // sinusoidal and keyframes: the axis of the angle
    std::vector<Keyframe> keyframes;   // in time order; held before the first and after the last
};

// The degrees of freedom a dynamic body may have locked (world axes).
inline constexpr const char* kBodyAxisNames[6] = {"x", "y", "z", "rx", "ry", "rz"};

// The faces of a box, in the order of their bits (FaceBit, boundary/surface.h): the choices of
// BoundaryDesc::faces (a list of names, which stays strings; faceMask reads it).
inline constexpr const char* kFaceNames[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};

// How the renderer draws a boundary (docs/rendering.md, "Boundaries"): as its triangles (opaque
// walls), as its samples (the grey impostors of a method picture), as glass (transparent walls
// over the fluid), or not at all. auto: the scene's render.boundaries (there: triangles).
enum class BoundaryDraw : int { Auto, Triangles, Samples, Glass, Hidden };
template <>
struct EnumNames<BoundaryDraw> {
    using enum BoundaryDraw;
    static constexpr EnumName<BoundaryDraw> list[] = {{Auto, "auto"},
                                                      {Triangles, "triangles"},
                                                      {Samples, "samples"},
                                                      {Glass, "glass"},
                                                      {Hidden, "hidden"}};
};

struct BoundaryDesc {
    std::string name;
    BoundaryShape type = BoundaryShape::Box;
    Box box;
    Orientation orientation = Orientation::Inside;  // inside: fluid within (container); outside: obstacle
    std::vector<std::string> faces{"-x", "+x", "-y", "+y", "-z", "+z"};
    BoundaryCondition bc;
    float beta = 1.f;  // tangential factor (1 free slip, 0 no slip)
    Vec3 velocity;     // rigid velocity of the surface [m/s] (motion constant)
    MotionDesc motion;
    // A rigid body pushed by the fluid (docs/bodies.md): an obstacle box or closed mesh with a
    // density or a mass; `fixed` lists the locked degrees of freedom (kBodyAxisNames).
    bool dynamic = false;
    std::optional<float> density;      // [kg/m^3] (in 2-D per unit depth, like the fluid)
    std::optional<float> mass;         // [kg] (2-D: per unit depth)
    std::vector<std::string> fixed;
    float restitution = 0.f;           // of the body's contact with the other boundaries
    // type "mesh": the file (resolved against the scene's folder by the loader, which also sets
    // `box` to the transformed bounding box), its transform, and the sides that are walls.
    std::string mesh;
    MeshTransform transform;
    MeshSides sides = MeshSides::Auto;
    // Drawing only (docs/rendering.md): this boundary's style (auto: render.boundaries) and
    // colour (unset: the mesh's material, else render.wall_color).
    BoundaryDraw draw = BoundaryDraw::Auto;
    std::optional<Vec3> color;
};

// Whether a boundary moves (prescribed or dynamic).
inline bool isMoving(const BoundaryDesc& b) {
    const MotionDesc& m = b.motion;
    if (b.dynamic) return true;
    if (m.type == MotionType::Constant) return length2(b.velocity) > 0.f || length2(m.angularVelocity) > 0.f;
    if (m.type == MotionType::Sinusoidal) return m.frequency > 0.f && (m.amplitude != 0.f || m.angleAmplitude != 0.f);
    return !m.keyframes.empty();
}

struct FluidBlock {
    Box box;
    Vec3 velocity;
    std::string mesh;  // fill a closed mesh instead of the box (the loader sets `box` to its bounds)
    MeshTransform transform;
};

// sim/probes.h says what each measures.
enum class ProbeType : int { Pressure, Height, SurgeFront, WallPressure, WallForce, WallProfile };
template <>
struct EnumNames<ProbeType> {
    using enum ProbeType;
    static constexpr EnumName<ProbeType> list[] = {{Pressure, "pressure"},
                                                   {Height, "height"},
                                                   {SurgeFront, "surge_front"},
                                                   {WallPressure, "wall_pressure"},
                                                   {WallForce, "wall_force"},
                                                   {WallProfile, "wall_profile"}};
};

struct ProbeDesc {
    std::string name;
    std::optional<ProbeType> type;  // required: the loader refuses a probe without one
    Vec3 position;     // pressure: the point; height: x, y of the vertical line; wall_*: a wall point
    float origin = 0.f;    // surge_front: x of the back wall (front = x_max - origin)
    float floor = 0.f;     // surge_front: z of the floor
    Vec3 normal;           // wall_*: the wall's normal into the fluid; zero = from the surface
    float halfWidth = 0.f; // wall_profile: lateral half-width of the patch [m] (required)
    float depth = 0.f;     // wall_profile: how far from the wall [m]; 0 = 8 spacings
};

// One key of a camera path (docs/scene-format.md, "camera"): the orbit parameters at `time`
// [s of simulated time]; a field left out takes the camera's own value (CameraDesc).
struct CameraKeyframe {
    double time = 0.0;
    std::optional<Vec3> target;
    std::optional<float> distance, azimuth, elevation, fov;  // [m], degrees
};

// The orbit camera: its pose (target, distance, azimuth, elevation, fov) and, optionally, a path
// over simulated time: keyframes interpolated by a monotone cubic per field (sim/camera_path.h),
// plus orbitSpeed * t on the azimuth. cameraAt() gives the pose at a time.
struct CameraDesc {
    Vec3 target{0.5f, 0.5f, 0.25f};
    float distance = 2.5f, azimuth = -60.f, elevation = 25.f, fov = 40.f;  // degrees
    float orbitSpeed = 0.f;  // [deg/s] added to the azimuth: orbitSpeed * t
    std::vector<CameraKeyframe> keyframes;  // strictly increasing times, all >= 0
};

// A named view (docs/rendering.md, "Named views"): `orilla render` draws every frame once per
// view, into frames/<name>/ and a video per view. Its camera starts from the scene's camera
// (the fields a view leaves out), keyframes excepted: a view's path is its own.
struct ViewDesc {
    std::string name;
    CameraDesc camera;
};

// The scalar that colours the particles (render/particle_pack.h).
enum class ColorField : int { Velocity, Pressure, Density, DensityError, Boundary };
template <>
struct EnumNames<ColorField> {
    using enum ColorField;
    static constexpr EnumName<ColorField> list[] = {{Velocity, "velocity"},
                                                    {Pressure, "pressure"},
                                                    {Density, "density"},
                                                    {DensityError, "density_error"},
                                                    {Boundary, "boundary"}};
};

// The look of a rendered frame (docs/rendering.md, "Boundaries"); `orilla run` does not use it.
struct RenderDesc {
    BoundaryDraw boundaries = BoundaryDraw::Auto;  // auto: triangles
    Vec3 wallColor{0.62f, 0.62f, 0.64f};           // linear RGB in [0, 1]
    float glassOpacity = 0.18f;                    // glass walls facing the eye
    Vec3 background{0.11f, 0.12f, 0.14f};
    std::optional<Vec3> lightDirection;  // world, towards the key light; unset: from the upper
                                         // left behind the camera (it follows the camera)
    // The screen-space surface (orilla render --surface; docs/rendering.md, "The water surface"):
    Vec3 waterColor{0.05f, 0.25f, 0.45f};  // scattered in thick water (linear RGB)
    Vec3 absorption{14.f, 5.f, 2.5f};      // Beer-Lambert, per channel [1/m]
    // A particle whose density (walls included) is below this fraction of the rest density is
    // spray: a droplet or the thinnest sheet, drawn white outside the surface; 0 = no spray.
    // (A lone particle carries m W(0) / rho0 = 0.18 at a support of 2.4 spacings, a flat free
    // surface about 0.55.)
    float spray = 0.35f;
    bool surfaceField = false;  // tint the water by the colour field (with its colour bar)
    // What the water reflects: an equirectangular image (z up; absolute after loading, resolved
    // against the scene's folder); empty: a sky gradient over the background.
    std::string environment;
    // Impostors as point sprites where the camera keeps away from the domain (render/renderer.h).
    bool pointSprites = true;
    // Where those sprites are small, the fluid's rasterised by a compute shader (render/renderer.h).
    bool computeSplats = true;
};

// A boundary's style with `auto` resolved: its own, else the scene's, else triangles.
inline BoundaryDraw drawStyleOf(const RenderDesc& r, const BoundaryDesc& b) {
    if (b.draw != BoundaryDraw::Auto) return b.draw;
    return r.boundaries == BoundaryDraw::Auto ? BoundaryDraw::Triangles : r.boundaries;
}

// How the snapshots saved every output.snapshot_every are stored (sim/state_io.h,
// docs/rendering.md): the full state (bit-exact, what --resume needs), or for rendering only the
// fluid's positions, velocities, density and pressure (and the boundaries' rigid states) as
// float32 (compact) or as half floats, positions relative to 4-spacing blocks (half).
enum class SnapshotPrecision : int { Full, Compact, Half };
template <>
struct EnumNames<SnapshotPrecision> {
    using enum SnapshotPrecision;
    static constexpr EnumName<SnapshotPrecision> list[] = {
        {Full, "full"}, {Compact, "compact"}, {Half, "half"}};
};

struct OutputDesc {
    // Keep the last step's acceleration (FluidView::a, 16 B a particle) for the snapshots and the
    // exports; off, they leave it out (Modak-Sotelino keeps it whatever: its predictor reads it).
    bool acceleration = true;
    double snapshotEvery = 0.0;  // [s] of simulated time; 0 = only at the end
    SnapshotPrecision snapshotPrecision = SnapshotPrecision::Full;  // of the periodic snapshots
    // The surface mesh of `--export surface.ply,surface.obj` (sim/export/surface_mesh.h), in fluid
    // spacings: the marching grid's cell, the colour field's kernel support, and its iso level.
    double surfaceCell = 0.5;
    double surfaceSupport = 2.5;
    double surfaceIso = 0.5;
    double probeInterval = 0.0;  // [s]; 0 = every step
    double profileInterval = 0.1;  // [s] between rows of profiles.csv (wall_profile probes)
    int fps = 30;
    int width = 1280, height = 720;
    ColorField color = ColorField::Velocity;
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
    std::vector<ViewDesc> views;  // none: the one view of `camera`
    RenderDesc render;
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
