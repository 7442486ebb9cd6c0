// Scene files: JSON -> SceneDesc with strict validation (unknown keys and bad values are errors
// that name the file and the JSON pointer), `--set key=value` overrides applied before
// validation, and the effective parameters written back as a loadable scene (params.json).
#pragma once

#include <string>
#include <vector>

#include "sim/params.h"
#include "sim/scene.h"

namespace orilla {

// Reads `path`, applies `overrides` ("solver.eta=0.005", "boundaries.0.beta=0"), validates.
SceneDesc loadScene(const std::string& path, const std::vector<std::string>& overrides = {});
SceneDesc parseScene(Json doc, const std::string& source,
                     const std::vector<std::string>& overrides = {});
// A SceneDesc built in code (bench, tests, compare's variants) gets the file's validation: it is
// written out and read back, so that an unknown choice or a value out of range is the same error,
// naming the parameter, as in a file — never a silent fallback in a model. Simulation calls it.
void checkScene(const SceneDesc& scene);
// Every parameter with its effective value: loading it gives the same scene.
Json sceneToJson(const SceneDesc& scene);
// Applies one "dotted.path=value" to a JSON document (value parsed as JSON, else a string).
// Sets the Perea-Cordero switches to the paper as printed (boundary.reading = paper_literal).
void applyPaperLiteralReading(BoundaryMethodParams& b);
void applyOverride(Json& doc, const std::string& assignment);

}  // namespace orilla
