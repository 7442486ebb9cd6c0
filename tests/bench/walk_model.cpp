// A model of how the lanes of a GPU warp walk the grid in the density pass, on a saved state: 32
// consecutive particles of an order form a warp, each lane walks its own rows (or cells) of
// candidates, and the lanes step through the walk together, so a warp iterates as often as its
// longest lane and runs the accept branch whenever any lane accepts. It counts, per particle, the
// candidate tests and accepted pairs, the lanes active per test and per accept, and the modelled
// warp instructions and lanes per instruction, for the cell order of the code and for others.
// docs/BENCHMARKS.md, "The lanes' walks, modelled".
//
// usage: orilla_walk_model RUN_DIR/snapshots/step_N.bin RUN_DIR/run.json
// (a full snapshot and the run.json of the run that wrote it: its support radius and domain)
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/grid.h"
#include "sim/state_io.h"

using namespace orilla;

namespace {

// Instructions a step of the walk costs, fitted to Nsight Compute's counts of the density pass on
// an H100 (the 1M dam break's first steps and its state at t = 1.5 s, warp and thread
// instructions): a row's set-up, a candidate's test, an accepted pair's kernel and list record.
// The two-phase pass's record (an index store) and its pair over the row are estimates. The model
// counts instructions only: its -25 % for the two-phase pass came out as a 12 % slower pass on an
// H200, whose second gather of the row's positions waits on memory (docs/BENCHMARKS.md).
constexpr double kRow = 45, kTest = 19.6, kAccept = 48, kRecordIndex = 8, kRowPair = 52;

uint64_t spread3(uint32_t v) {  // the bits of v at every third position (Morton code)
    uint64_t x = v & 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
}

struct Counts {
    double laneRows = 0, warpRows = 0, laneTests = 0, warpTests = 0, laneAccepts = 0, warpAccepts = 0;
    double lanePairs = 0, warpPairs = 0;  // the two-phase pass's loop over the stored row
};

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: orilla_walk_model SNAPSHOT RUN_JSON\n");
        return 2;
    }
    const SimState state = readSnapshot(argv[1]);
    const nlohmann::json derived = nlohmann::json::parse(std::ifstream(argv[2])).at("derived");
    const float support = derived.at("support_radius");
    auto vec = [&](const char* key) {
        const auto& a = derived.at(key);
        return Vec3{a[0].get<float>(), a[1].get<float>(), a[2].get<float>()};
    };
    // The code's default cells (search.cell_size = auto): half the support, 25 rows of 5 cells.
    const GridGeometry g =
        GridGeometry::make(vec("domain_min"), vec("domain_max"), support, 3, GridGeometry::CellSize::HalfSupport);
    const int n = static_cast<int>(state.x.size());
    std::vector<int> cx(n), cy(n), cz(n), cell(n);
    for (int i = 0; i < n; ++i) {
        const Vec3 p = xyz(state.x[i]);
        cx[i] = g.coord(p.x, g.origin.x, g.nx);
        cy[i] = g.coord(p.y, g.origin.y, g.ny);
        cz[i] = g.coord(p.z, g.origin.z, g.nz);
        cell[i] = (cz[i] * g.ny + cy[i]) * g.nx + cx[i];
    }
    // The code's order: stably by cell (the state is in the last step's order).
    std::vector<int> linear(n);
    std::iota(linear.begin(), linear.end(), 0);
    std::stable_sort(linear.begin(), linear.end(), [&](int a, int b) { return cell[a] < cell[b]; });
    std::vector<std::vector<int>> members(g.cellCount());
    for (int i : linear) members[cell[i]].push_back(i);
    const float r2max = support * support;
    auto neighbours = [&](int i, int j) { return length2(xyz(state.x[i]) - xyz(state.x[j])) < r2max; };

    // A lane's walk: for each step (a row of 2 reach + 1 cells, or one cell) its candidates; the
    // cells clamped to the grid as GridView::forEachCandidateRange clamps them.
    auto walk = [&](int i, bool rows, std::vector<std::vector<int>>& steps) {
        steps.clear();
        const int r = g.reach;
        for (int z = std::max(cz[i] - r, 0); z <= std::min(cz[i] + r, g.nz - 1); ++z)
            for (int y = std::max(cy[i] - r, 0); y <= std::min(cy[i] + r, g.ny - 1); ++y) {
                if (rows) steps.emplace_back();
                for (int x = std::max(cx[i] - r, 0); x <= std::min(cx[i] + r, g.nx - 1); ++x) {
                    if (!rows) steps.emplace_back();
                    const std::vector<int>& m = members[(z * g.ny + y) * g.nx + x];
                    steps.back().insert(steps.back().end(), m.begin(), m.end());
                }
            }
    };
    auto count = [&](const std::vector<int>& order, bool rows) {
        Counts c;
        std::vector<std::vector<int>> steps[32];
        for (int w0 = 0; w0 < n; w0 += 32) {
            const int lanes = std::min(32, n - w0);
            size_t longest = 0;
            int mostPairs = 0;
            for (int l = 0; l < lanes; ++l) {
                walk(order[w0 + l], rows, steps[l]);
                longest = std::max(longest, steps[l].size());
            }
            std::vector<int> pairs(lanes, 0);
            for (size_t t = 0; t < longest; ++t) {
                size_t mostTests = 0;
                for (int l = 0; l < lanes; ++l)
                    if (t < steps[l].size()) {
                        mostTests = std::max(mostTests, steps[l][t].size());
                        c.laneTests += steps[l][t].size();
                        c.laneRows += 1;
                    }
                c.warpRows += 1;
                c.warpTests += mostTests;
                for (size_t k = 0; k < mostTests; ++k) {
                    bool any = false;
                    for (int l = 0; l < lanes; ++l)
                        if (t < steps[l].size() && k < steps[l][t].size() && neighbours(order[w0 + l], steps[l][t][k])) {
                            any = true;
                            c.laneAccepts += 1;
                            ++pairs[l];
                        }
                    c.warpAccepts += any;
                }
            }
            for (int p : pairs) mostPairs = std::max(mostPairs, p);
            c.lanePairs += std::accumulate(pairs.begin(), pairs.end(), 0.0);
            c.warpPairs += mostPairs;
        }
        return c;
    };

    std::vector<int> morton(n);
    std::iota(morton.begin(), morton.end(), 0);
    std::vector<uint64_t> key(n);
    for (int i = 0; i < n; ++i) key[i] = spread3(cx[i]) | spread3(cy[i]) << 1 | spread3(cz[i]) << 2;
    std::stable_sort(morton.begin(), morton.end(), [&](int a, int b) { return key[a] < key[b]; });
    std::vector<int> bricks(n);  // bricks of 8^3 cells in the linear order, the linear order inside
    std::iota(bricks.begin(), bricks.end(), 0);
    {
        const int b = 8, bx = (g.nx + b - 1) / b, by = (g.ny + b - 1) / b;
        std::vector<int64_t> k8(n);
        for (int i = 0; i < n; ++i)
            k8[i] = ((int64_t(cz[i] / b) * by + cy[i] / b) * bx + cx[i] / b) * b * b * b +
                    ((cz[i] % b) * b + cy[i] % b) * b + cx[i] % b;
        std::stable_sort(bricks.begin(), bricks.end(), [&](int a, int c) { return k8[a] < k8[c]; });
    }
    struct Variant {
        const char* name;
        const std::vector<int>* order;
        bool rows;
    };
    const Variant variants[] = {{"linear cells, 25 rows (the code)", &linear, true},
                                {"Morton cells, 125 cells", &morton, false},
                                {"bricks of 8^3 cells, 25 rows (as if each were one range)", &bricks, true}};
    std::printf("%d particles, t = %.4g s, support %.4g m, %d x %d x %d half-support cells\n", n, state.time, support,
                g.nx, g.ny, g.nz);
    std::printf("| order | tests/particle | pairs/particle | lanes a test | lanes an accept | one phase: warp inst/particle "
                "| lanes/inst | two phases: warp inst/particle | lanes/inst |\n|---|---|---|---|---|---|---|---|---|\n");
    for (const Variant& v : variants) {
        const Counts c = count(*v.order, v.rows);
        const double warp1 = kRow * c.warpRows + kTest * c.warpTests + kAccept * c.warpAccepts;
        const double thread1 = kRow * c.laneRows + kTest * c.laneTests + kAccept * c.laneAccepts;
        const double warp2 = kRow * c.warpRows + kTest * c.warpTests + kRecordIndex * c.warpAccepts + kRowPair * c.warpPairs;
        const double thread2 = kRow * c.laneRows + kTest * c.laneTests + kRecordIndex * c.laneAccepts + kRowPair * c.lanePairs;
        std::printf("| %s | %.1f | %.1f | %.1f | %.1f | %.0f | %.1f | %.0f | %.1f |\n", v.name, c.laneTests / n,
                    c.laneAccepts / n, c.laneTests / c.warpTests, c.laneAccepts / c.warpAccepts, warp1 / n, thread1 / warp1,
                    warp2 / n, thread2 / warp2);
    }
    return 0;
}
