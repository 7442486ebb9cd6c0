// The reference data of assets/data/ (experiments by others, with their provenance lines),
// embedded at build time (app/embed_data.cmake).
#pragma once

#include <string>
#include <vector>

namespace orilla::app {

struct EmbeddedFile {
    const char* name;  // file name in assets/data/
    const char* text;
};
const std::vector<EmbeddedFile>& embeddedData();

}  // namespace orilla::app
