#include "sim/boundary/wall_fraction.h"

#include <cmath>
#include <vector>

namespace orilla {

// The kernel's marginal along one axis, f(z) = integral of W over the plane (3-D) or line (2-D)
// at offset z: 3-D f(z) = int_{|z|}^{r_s} W(r) 2 pi r dr; 2-D f(z) = 2 int_0^{sqrt(r_s^2 - z^2)}
// W(sqrt(z^2 + x^2)) dx. Both by Simpson's rule in double; F by the trapezoid rule on a fine grid,
// normalised so that F(r_s) = 1 (the table's own quadrature error, ~1e-7, does not become a wall).
WallFraction WallFraction::make(const CubicSpline& kernel, int dimension, float spacing) {
    const double rs = kernel.supportRadius;
    auto W = [&](double r) { return static_cast<double>(kernel.W(static_cast<float>(r))); };
    auto simpson = [](auto&& g, double a, double b, int n) {
        if (b <= a) return 0.0;
        const double hstep = (b - a) / n;
        double s = g(a) + g(b);
        for (int i = 1; i < n; ++i) s += g(a + i * hstep) * (i % 2 ? 4.0 : 2.0);
        return s * hstep / 3.0;
    };
    auto marginal = [&](double z) {
        z = std::fabs(z);
        if (z >= rs) return 0.0;
        if (dimension == 3)
            return simpson([&](double r) { return W(r) * 2.0 * M_PI * r; }, z, rs, 400);
        const double xmax = std::sqrt(rs * rs - z * z);
        return 2.0 * simpson([&](double x) { return W(std::sqrt(z * z + x * x)); }, 0.0, xmax, 400);
    };
    const int fine = 64 * kIntervals;
    std::vector<double> fz(fine + 1), Fz(fine + 1);
    for (int i = 0; i <= fine; ++i) fz[i] = marginal(rs * i / fine);
    Fz[0] = 0;
    for (int i = 1; i <= fine; ++i) Fz[i] = Fz[i - 1] + 0.5 * (fz[i - 1] + fz[i]) * rs / fine;
    const double half = Fz[fine];  // the integral over one side, 1/2 up to quadrature error

    // The wall region's moments: inner integrals over the plane at depth z behind the particle
    // (In with (u.n)^2 = z^2 outside, It with one tangential coordinate squared), then
    // cumulative from r_s down to phi.
    auto dWdrOverR = [&](double r) {
        if (r <= 0) r = 1e-9 * rs;
        return static_cast<double>(kernel.dWdr(static_cast<float>(r))) / r;
    };
    std::vector<double> In(fine + 1), It(fine + 1);
    for (int i = 0; i <= fine; ++i) {
        const double z = rs * i / fine;
        if (z >= rs) { In[i] = It[i] = 0; continue; }
        const double rmax = std::sqrt(rs * rs - z * z);
        if (dimension == 3) {
            In[i] = simpson([&](double q) { return dWdrOverR(std::sqrt(q * q + z * z)) * 2.0 * M_PI * q; },
                            0.0, rmax, 200);
            It[i] = simpson([&](double q) { return dWdrOverR(std::sqrt(q * q + z * z)) * M_PI * q * q * q; },
                            0.0, rmax, 200);
        } else {
            In[i] = 2.0 * simpson([&](double x) { return dWdrOverR(std::sqrt(x * x + z * z)); }, 0.0, rmax, 200);
            It[i] = 2.0 * simpson([&](double x) { return dWdrOverR(std::sqrt(x * x + z * z)) * x * x; },
                                  0.0, rmax, 200);
        }
        In[i] *= z * z;
    }
    std::vector<double> Mn(fine + 1, 0), Mt(fine + 1, 0);
    for (int i = fine - 1; i >= 0; --i) {
        Mn[i] = Mn[i + 1] + 0.5 * (In[i] + In[i + 1]) * rs / fine;
        Mt[i] = Mt[i + 1] + 0.5 * (It[i] + It[i + 1]) * rs / fine;
    }

    WallFraction t;
    t.supportRadius = kernel.supportRadius;
    t.invStep = static_cast<float>(kIntervals / rs);
    for (int k = 0; k <= kIntervals; ++k) {
        const int i = k * (fine / kIntervals);
        t.cdf[k] = static_cast<float>(0.5 + 0.5 * Fz[i] / half);
        t.pdf[k] = static_cast<float>(0.5 * fz[i] / half);
        t.normalMoment[k] = static_cast<float>(Mn[i]);
        t.tangentMoment[k] = static_cast<float>(Mt[i]);
    }

    // Lattice sums: the bulk, and the half space of rows at offsets z >= -phi_k (the particle's
    // own row included), in units of rho0 (m = rho0 s^D).
    const double sp = spacing;
    const int r = static_cast<int>(std::ceil(rs / sp)) + 1;
    const int ry = dimension == 3 ? r : 0;
    const double cell = std::pow(sp, dimension);
    auto rowSum = [&](int iz) {
        double sum = 0;
        for (int iy = -ry; iy <= ry; ++iy)
            for (int ix = -r; ix <= r; ++ix)
                sum += W(std::sqrt(double(ix * ix + iy * iy + iz * iz)) * sp);
        return sum * cell;
    };
    double bulk = 0;
    for (int iz = -r; iz <= r; ++iz) bulk += rowSum(iz);
    std::vector<double> phiK, corrK;
    for (int k = 0; (k + 0.5) * sp < rs; ++k) {
        const double phi = (k + 0.5) * sp;
        double half = 0;
        for (int iz = -k; iz <= r; ++iz) half += rowSum(iz);  // rows at iz*s >= -phi
        const double continuum = 1.0 - t.F(static_cast<float>(phi));  // the wall share 1 - gamma
        phiK.push_back(phi);
        corrK.push_back((bulk - half) - continuum);
    }
    for (int k = 0; k <= kIntervals; ++k) {
        const double phi = rs * k / kIntervals;
        double c = 0;
        if (phiK.empty() || phi >= rs) c = 0;
        else if (phi <= phiK.front()) c = corrK.front();
        else {
            size_t j = 0;
            while (j + 1 < phiK.size() && phiK[j + 1] < phi) ++j;
            const double p1 = j + 1 < phiK.size() ? phiK[j + 1] : rs;
            const double c1 = j + 1 < phiK.size() ? corrK[j + 1] : 0.0;
            c = corrK[j] + (c1 - corrK[j]) * (phi - phiK[j]) / (p1 - phiK[j]);
        }
        t.latticeCorrection[k] = static_cast<float>(c);
    }
    return t;
}

}  // namespace orilla
