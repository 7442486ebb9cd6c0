// The boundary methods as the commands that run several of them name them (`orilla compare`,
// `orilla validate`): METHOD or METHOD:READING, a folder label and the title of the figures.
#pragma once

#include <string>
#include <vector>

#include "sim/scene.h"

namespace orilla::app {

struct MethodSpec {
    BoundaryMethod method = BoundaryMethod::Akinci2012;
    Reading reading = Reading::Default;
    std::string label;  // folder name: method or method_reading
    std::string title;  // as in the figures
    // The --set overrides that select it.
    std::vector<std::string> overrides() const {
        return {std::string("boundary.method=") + enumName(method),
                std::string("boundary.reading=") + enumName(reading)};
    }
};

// A fixed index per method (perea_cordero, oger2006, becker2009, akinci2012, then the same with
// the paper_literal reading): the same colour for a method whatever the list.
int methodIndex(const MethodSpec& m);
// Throws Error naming --methods for an unknown method or reading.
MethodSpec parseMethodSpec(const std::string& spec);
// The comma-separated value of --methods (empty items skipped); UsageError when nothing is left.
std::vector<std::string> splitMethodList(const std::string& text);
// Parses a list, refusing a method listed twice.
std::vector<MethodSpec> parseMethodSpecs(const std::vector<std::string>& specs);

}  // namespace orilla::app
