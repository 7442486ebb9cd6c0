// The parameter table: every tunable of a scene described once (key, kind, range, choices, unit,
// group, label, help). The scene loader, `--set`, the effective-parameters file (params.json) and
// the ImGui panel all walk these tables, so a parameter added here is loadable, settable, dumped
// and shown. A choice is an enum of scene.h: the table reads and writes it by the names listed next
// to the enum (EnumNames), and its `choices` are those names. Host-only (nlohmann::json); kernels
// see the plain structs of scene.h.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/scene.h"

namespace orilla {

using Json = nlohmann::ordered_json;

enum class ParamKind { Number, Integer, Boolean, Choice, Text, Vector3, NumberOrAuto, ChoiceList };

// How the interactive panel (render/panel.h) applies a change. Live: between two steps, the
// simulation rebuilt around its current particles (positions, velocities, time carried over);
// OnReset: the simulation restarts from the scene's initial state; View: the picture only (camera,
// colour field), the simulation untouched; Hidden: not on the panel (names, output files).
enum class ParamApply { OnReset, Live, View, Hidden };

struct ParamInfo {
    std::string key;  // dotted path inside its table: "solver.eta"
    ParamKind kind = ParamKind::Number;
    std::string unit, help;
    std::string group;  // the section of a panel or a help listing: "Boundary: Perea-Cordero"
    std::string label;  // human-readable name: "θ_min"
    ParamApply apply = ParamApply::OnReset;
    double minValue = -std::numeric_limits<double>::infinity();
    double maxValue = std::numeric_limits<double>::infinity();
    bool minExclusive = false;
    std::vector<std::string> choices;
    std::function<Json(const void*)> get;
    // Validates `value` (throws Error naming `where`) and stores it.
    std::function<void(const ParamInfo& self, void* target, const Json& value,
                       const std::string& where)>
        set;

    void assign(void* target, const Json& value, const std::string& where) const {
        set(*this, target, value, where);
    }

    std::string rangeText() const;
};

class ParamTable {
public:
    std::vector<ParamInfo> entries;
    const ParamInfo* find(const std::string& key) const;
    bool hasPrefix(const std::string& prefix) const;  // some key starts with "prefix."
    std::string closest(const std::string& key) const;  // for "did you mean" hints
};

const ParamTable& sceneParamTable();     // on SceneDesc: fluid.*, solver.*, boundary.*, ...
const ParamTable& fluidBlockParamTable();  // on FluidBlock: fluid_blocks[i].*
const ParamTable& boundaryParamTable();    // on BoundaryDesc: boundaries[i].*
const ParamTable& probeParamTable();       // on ProbeDesc: probes[i].*

// Reads a JSON object into `target` through `table`; unknown keys are errors naming
// `source` and the JSON pointer.
void readObject(const Json& object, const ParamTable& table, void* target,
                const std::string& source, const std::string& pointer);
// The table's values of `target` as a nested JSON object.
Json writeObject(const ParamTable& table, const void* target);

}  // namespace orilla
