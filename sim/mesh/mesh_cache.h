// On-disk cache of mesh samples: $XDG_CACHE_HOME/orilla/samples (or ~/.cache/orilla/samples),
// one file per key = hash(mesh file content, transform, spacing, offset, orientation, sides,
// feature angle, sampler version). Written to a temporary name and renamed (atomic on POSIX),
// so concurrent runs never read half a file. `orilla run --no-cache` skips it.
#pragma once

#include <functional>
#include <string>

#include "sim/mesh/mesh_sampler.h"

namespace orilla::mesh {

void setCacheEnabled(bool enabled);
bool cacheEnabled();
std::string cacheDirectory();  // "" when neither XDG_CACHE_HOME nor HOME is set

// The samples for `key`: read from the cache, or computed and stored.
SurfaceSamples cachedSamples(uint64_t key, const std::function<SurfaceSamples()>& compute);
uint64_t sampleKey(const LoadedMesh& m, const SampleOptions& o, bool twoSided);

}  // namespace orilla::mesh
