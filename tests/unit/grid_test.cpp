// The uniform-grid neighbour search against brute force: random points in 2-D and 3-D, points on
// cell faces, pairs exactly at the support radius, negative coordinates, points outside the
// domain (clamped to border cells), and the sort's stability and cellStart consistency.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "sim/core/backend.h"
#include "sim/core/memory.h"
#include "sim/grid.h"

using namespace orilla;

namespace {

using PairSet = std::set<std::pair<uint32_t, uint32_t>>;

// Neighbour pairs (by original index) found by the grid walk (pruned or plain 27-cell walk).
PairSet walkPairs(const std::vector<Vec4>& points, float radius, Vec3 lo, Vec3 hi, int dim,
                  bool pruned, GridGeometry::CellSize cells) {
    GridGeometry g = GridGeometry::make(lo, hi, radius, dim, cells);
    g.prune = pruned;
    NeighborGrid grid(Backend::Cpu, g);
    grid.build(points.data(), static_cast<int>(points.size()));
    std::vector<Vec4> sorted(points.size());
    for (size_t i = 0; i < points.size(); ++i) sorted[i] = points[grid.order()[i]];
    const GridView view = grid.view(sorted.data());
    PairSet out;
    for (size_t i = 0; i < sorted.size(); ++i)
        view.forEachNeighbor(xyz(sorted[i]), radius * radius, [&](int j, Vec3, float) {
            if (static_cast<size_t>(j) != i)
                out.emplace(grid.order()[i], grid.order()[j]);
        });
    return out;
}

// Every walk — plain and pruned, cells of the support and of half the support — must find the
// same pairs (and the caller checks them against brute force).
PairSet gridPairs(const std::vector<Vec4>& points, float radius, Vec3 lo, Vec3 hi, int dim) {
    using C = GridGeometry::CellSize;
    const PairSet plain = walkPairs(points, radius, lo, hi, dim, false, C::Support);
    EXPECT_EQ(plain, walkPairs(points, radius, lo, hi, dim, true, C::Support)) << "pruned 27-cell walk";
    EXPECT_EQ(plain, walkPairs(points, radius, lo, hi, dim, false, C::HalfSupport)) << "125-cell walk";
    EXPECT_EQ(plain, walkPairs(points, radius, lo, hi, dim, true, C::HalfSupport)) << "pruned 125";
    EXPECT_EQ(plain, walkPairs(points, radius, lo, hi, dim, false, C::DoubleSupport)) << "8-cell block";
    EXPECT_EQ(plain, walkPairs(points, radius, lo, hi, dim, true, C::DoubleSupport)) << "pruned block";
    return plain;
}

PairSet brutePairs(const std::vector<Vec4>& points, float radius) {
    PairSet out;
    for (size_t i = 0; i < points.size(); ++i)
        for (size_t j = 0; j < points.size(); ++j) {
            if (i == j) continue;
            const Vec3 d{points[i].x - points[j].x, points[i].y - points[j].y, points[i].z - points[j].z};
            if (dot(d, d) < radius * radius) out.emplace(i, j);
        }
    return out;
}

std::vector<Vec4> randomPoints(int n, Vec3 lo, Vec3 hi, int dim, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::vector<Vec4> p(n);
    for (auto& q : p) {
        q.x = lo.x + (hi.x - lo.x) * u(rng);
        q.y = dim == 3 ? lo.y + (hi.y - lo.y) * u(rng) : 0.f;
        q.z = lo.z + (hi.z - lo.z) * u(rng);
    }
    return p;
}

TEST(NeighborGrid, MatchesBruteForceOnRandomPoints3D) {
    const Vec3 lo{-1.f, -0.5f, -2.f}, hi{1.f, 0.7f, 0.3f};  // negative coordinates included
    const auto p = randomPoints(3000, lo, hi, 3, 1);
    const PairSet a = gridPairs(p, 0.11f, lo, hi, 3), b = brutePairs(p, 0.11f);
    EXPECT_GT(b.size(), 1000u);
    EXPECT_EQ(a, b);
}

TEST(NeighborGrid, MatchesBruteForceOnRandomPoints2D) {
    const Vec3 lo{-0.3f, 0.f, -0.2f}, hi{0.5f, 0.f, 0.6f};
    const auto p = randomPoints(2000, lo, hi, 2, 2);
    const PairSet a = gridPairs(p, 0.03f, lo, hi, 2), b = brutePairs(p, 0.03f);
    EXPECT_GT(b.size(), 1000u);
    EXPECT_EQ(a, b);
}

TEST(NeighborGrid, LatticeOnCellFacesAndExactSupportDistance) {
    // A lattice whose spacing divides the cell: many points sit exactly on cell faces, and many
    // pairs are exactly at the support radius (r = 2 spacings = the cell size).
    const float s = 0.05f, radius = 2 * s;
    std::vector<Vec4> p;
    for (int i = -6; i <= 6; ++i)
        for (int j = -6; j <= 6; ++j)
            for (int k = -6; k <= 6; ++k) p.push_back(Vec4{i * s, j * s, k * s, 0});
    const Vec3 lo{-6 * s, -6 * s, -6 * s}, hi{6 * s, 6 * s, 6 * s};
    const PairSet a = gridPairs(p, radius, lo, hi, 3), b = brutePairs(p, radius);
    EXPECT_EQ(a, b);
    // The same with the radius a hair above the lattice distance: exact-distance pairs join.
    const float wider = radius * (1 + 1e-5f);
    EXPECT_EQ(gridPairs(p, wider, lo, hi, 3), brutePairs(p, wider));
    EXPECT_GT(brutePairs(p, wider).size(), b.size());
}

TEST(NeighborGrid, PointsOutsideTheDomainStayExact) {
    // Escaped particles clamp into the border cells; the walk must still find their pairs.
    const Vec3 lo{0.f, 0.f, 0.f}, hi{1.f, 1.f, 1.f};
    auto p = randomPoints(800, lo, hi, 3, 3);
    auto out = randomPoints(400, Vec3{-3.f, -2.f, 1.2f}, Vec3{-1.f, 4.f, 2.f}, 3, 4);
    p.insert(p.end(), out.begin(), out.end());
    EXPECT_EQ(gridPairs(p, 0.2f, lo, hi, 3), brutePairs(p, 0.2f));
}

static void expectStableSortAndConsistentCellStart(int n, float support) {
    const Vec3 lo{0.f, 0.f, 0.f}, hi{1.f, 1.f, 1.f};
    const auto p = randomPoints(n, lo, hi, 3, 5);
    const GridGeometry g = GridGeometry::make(lo, hi, support, 3);
    NeighborGrid grid(Backend::Cpu, g);
    grid.build(p.data(), static_cast<int>(p.size()));
    const int* order = grid.order();
    const std::vector<int> starts = grid.hostCellStart();
    const int* start = starts.data();
    EXPECT_EQ(start[0], 0);
    EXPECT_EQ(start[g.cellCount()], static_cast<int>(p.size()));
    std::vector<int> seen(p.size(), 0);
    for (int c = 0; c < g.cellCount(); ++c) {
        ASSERT_LE(start[c], start[c + 1]);
        for (int i = start[c]; i < start[c + 1]; ++i) {
            EXPECT_EQ(g.cellOf(xyz(p[order[i]])), c);
            if (i > start[c]) {
                EXPECT_LT(order[i - 1], order[i]);  // stable: original order kept
            }
            ++seen[order[i]];
        }
    }
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
}

TEST(NeighborGrid, StableSortAndConsistentCellStart) { expectStableSortAndConsistentCellStart(5000, 0.1f); }

// The CPU sort's chunks (16384 particles) and buckets (runs of cells, at most 4096 of them): 60000
// particles in 54^3 cells: 4 chunks, 2461 buckets of 64 cells.
TEST(NeighborGrid, StableSortAcrossChunksAndBuckets) { expectStableSortAndConsistentCellStart(60000, 0.02f); }

// The fluid lends the sort its solve arrays (SortScratch): the same permutation and cellStart
// as with the grid's own buffers, on every backend, and the grid then holds no sort buffers.
static void expectLentScratchSortsAlike(Backend backend) {
    const Vec3 lo{0.f, 0.f, 0.f}, hi{1.f, 1.f, 1.f};
    const auto host = randomPoints(5000, lo, hi, 3, 6);
    const int n = static_cast<int>(host.size());
    Buffer<Vec4> p(backend, host.size());
    p.upload(host);
    const GridGeometry g = GridGeometry::make(lo, hi, 0.1f, 3, GridGeometry::CellSize::HalfSupport);
    NeighborGrid own(backend, g), lent(backend, g);
    own.build(p.data(), n);
    Buffer<Vec4> ints(backend, host.size()), temp(backend, host.size());  // aPressure, aOther
    lent.build(p.data(), n,
               SortScratch{reinterpret_cast<int*>(ints.data()), temp.data(), temp.size() * sizeof(Vec4)});
    EXPECT_EQ(lent.sortBytes(), 0u);
    EXPECT_GT(own.sortBytes(), 0u);
    auto down = [&](const int* d, size_t count) {
        std::vector<int> h(count);
        memory::copyToHost(backend, h.data(), d, count * sizeof(int));
        return h;
    };
    EXPECT_EQ(down(own.order(), n), down(lent.order(), n));
    EXPECT_EQ(own.hostCellStart(), lent.hostCellStart());
}

TEST(NeighborGrid, LentScratchSortsAsTheOwnBuffers) { expectLentScratchSortsAlike(Backend::Cpu); }

TEST(NeighborGrid, LentScratchSortsAsTheOwnBuffersOnCuda) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    expectLentScratchSortsAlike(Backend::Cuda);
}

// The cell ranges are 16-bit offsets within a row; a row holding more than 65535 particles (a
// pile of escaped particles clamped into a border row) keeps the 32-bit prefix for that build.
// Both forms must find every neighbour: the queries of the sparse points and of some in the pile
// against brute force, with 60,000 piled (compact) and 70,000 (wide).
TEST(NeighborGrid, RowsBeyondSixteenBitOffsetsKeepTheFullPrefix) {
    const Vec3 lo{0.f, 0.f, 0.f}, hi{1.f, 1.f, 1.f};
    const float radius = 0.1f;
    for (const int pile : {60000, 70000}) {
        auto p = randomPoints(pile, Vec3{-0.35f, 0.41f, 0.41f}, Vec3{-0.3f, 0.44f, 0.44f}, 3, 8);
        const auto sparse = randomPoints(1500, lo, hi, 3, 9);
        p.insert(p.end(), sparse.begin(), sparse.end());
        const GridGeometry g = GridGeometry::make(lo, hi, radius, 3, GridGeometry::CellSize::HalfSupport);
        NeighborGrid grid(Backend::Cpu, g);
        grid.build(p.data(), static_cast<int>(p.size()));
        EXPECT_EQ(grid.wide(), pile > GridView::kMaxRowParticles) << pile;
        EXPECT_EQ(grid.cellBytes(),
                  grid.wide() ? (g.cellCount() + 1) * sizeof(int)
                              : (g.ny * g.nz + 1) * sizeof(int) + size_t(g.ny) * g.nz * (g.nx + 1) * 2);
        std::vector<Vec4> sorted(p.size());
        for (size_t i = 0; i < p.size(); ++i) sorted[i] = p[grid.order()[i]];
        const GridView view = grid.view(sorted.data());
        long checked = 0;
        for (size_t q = pile - 50; q < p.size(); ++q) {
            std::set<int> walked, brute;
            view.forEachNeighbor(xyz(p[q]), radius * radius,
                                 [&](int j, Vec3, float) { walked.insert(grid.order()[j]); });
            for (size_t j = 0; j < p.size(); ++j) {
                const Vec3 d = xyz(p[q]) - xyz(p[j]);
                if (dot(d, d) < radius * radius) brute.insert(int(j));
            }
            ASSERT_EQ(walked, brute) << "point " << q << " with " << pile << " piled";
            checked += long(brute.size());
        }
        EXPECT_GT(checked, 50L * 60000) << "the piled queries see the pile";
    }
}

// A grid of no particles (a scene without boundary samples builds one): every cell empty, on
// every backend — on CUDA without a host array reaching a kernel.
static void expectEmptyBuildHasEmptyCells(Backend backend) {
    const GridGeometry g =
        GridGeometry::make({0, 0, 0}, {1, 1, 1}, 0.1f, 3, GridGeometry::CellSize::HalfSupport);
    NeighborGrid grid(backend, g);
    Buffer<Vec4> none(backend, 0);
    grid.build(none.data(), 0);
    memory::synchronize(backend);
    const std::vector<int> starts = grid.hostCellStart();
    ASSERT_EQ(starts.size(), size_t(g.cellCount()) + 1);
    EXPECT_TRUE(std::all_of(starts.begin(), starts.end(), [](int s) { return s == 0; }));
    EXPECT_FALSE(grid.wide());
}

TEST(NeighborGrid, EmptyBuildHasEmptyCells) { expectEmptyBuildHasEmptyCells(Backend::Cpu); }

TEST(NeighborGrid, EmptyBuildHasEmptyCellsOnCuda) {
    if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
    expectEmptyBuildHasEmptyCells(Backend::Cuda);
}

TEST(NeighborGrid, PrunedWalkVisitsFewerCandidates) {
    const float s = 0.01f, radius = 2.4f * s;
    std::vector<Vec4> p;
    for (int i = 0; i < 20; ++i)
        for (int j = 0; j < 20; ++j)
            for (int k = 0; k < 20; ++k) p.push_back(Vec4{i * s, j * s, k * s, 0});
    long counts[2][2] = {};  // [cells per support - 1][pruned]
    for (int k = 1; k <= 2; ++k) {
        const GridGeometry g = GridGeometry::make({0, 0, 0}, {0.2f, 0.2f, 0.2f}, radius, 3,
                                                  k == 1 ? GridGeometry::CellSize::Support
                                                         : GridGeometry::CellSize::HalfSupport);
        NeighborGrid grid(Backend::Cpu, g);
        grid.build(p.data(), static_cast<int>(p.size()));
        std::vector<Vec4> sorted(p.size());
        for (size_t i = 0; i < p.size(); ++i) sorted[i] = p[grid.order()[i]];
        const GridView view = grid.view(sorted.data());
        for (const auto& q : sorted) {
            view.forEachCandidateRange(xyz(q), [&](int b, int e) { counts[k - 1][0] += e - b; });
            view.forEachCandidateRange(
                xyz(q), [&](int b, int e) { counts[k - 1][1] += e - b; }, radius * radius);
        }
    }
    const double n = double(p.size());
    std::printf("  candidates per particle: 27 cells %.1f, pruned %.1f; 125 cells %.1f, pruned %.1f\n",
                counts[0][0] / n, counts[0][1] / n, counts[1][0] / n, counts[1][1] / n);
    EXPECT_LT(counts[0][1], 0.85 * counts[0][0]);
    EXPECT_LT(counts[1][1], 0.5 * counts[0][0]);
}

}  // namespace
