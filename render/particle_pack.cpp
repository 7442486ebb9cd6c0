#include "render/particle_pack.h"

#include <iterator>
#include <optional>

#include "sim/core/error.h"
#include "sim/core/parallel.h"

namespace orilla::render {

ColorField parseColorField(const std::string& name) {
    if (const std::optional<ColorField> f = enumFromName<ColorField>(name)) return *f;
    std::string list;  // "velocity, pressure, ... or boundary"
    const auto& names = EnumNames<ColorField>::list;
    for (size_t i = 0; i < std::size(names); ++i)
        list += std::string(i == 0 ? "" : i + 1 < std::size(names) ? ", " : " or ") + names[i].name;
    throw Error("colour field '" + name + "': expected " + list);
}

const char* colorFieldUnit(ColorField f) {
    switch (f) {
        case ColorField::Velocity: return "m/s";
        case ColorField::Pressure: return "Pa";
        case ColorField::Density: return "kg/m3";
        case ColorField::DensityError: return "rho/rho0 - 1";
        case ColorField::Boundary: return "flag";
    }
    return "";
}

void packFluid(Backend backend, const FluidView& f, ColorField field, float restDensity, Vec4* dst,
               float* relativeDensity) {
    const Vec4* x = f.x;
    const Vec4* v = f.v;
    const float* p = f.p;
    const float* rho = f.rho;
    const ColorField mode = field;
    const float invRho0 = 1.f / restDensity;
    const uint32_t* wall = f.wallFlags;  // the boundary model's per-particle flags, or null
    parallelFor(backend, "render_pack", f.n, SPH_LAMBDA(int i) {
        float s = 0.f;
        switch (mode) {
            case ColorField::Velocity: s = length(xyz(v[i])); break;
            case ColorField::Pressure: s = p[i]; break;
            case ColorField::Density: s = rho[i]; break;
            case ColorField::DensityError: s = rho[i] * invRho0 - 1.f; break;
            // 1: restricted by the wall in the last step (sim/fluid.h).
            case ColorField::Boundary: s = wall && (wall[i] & kWallRestricted) ? 1.f : 0.f; break;
        }
        dst[i] = Vec4{x[i].x, x[i].y, x[i].z, s};
        if (relativeDensity) relativeDensity[i] = rho[i] * invRho0;
    });
}

}  // namespace orilla::render
