#include "app/methods.h"

#include <algorithm>
#include <iterator>
#include <optional>
#include <sstream>

#include "app/cli.h"
#include "sim/core/error.h"

namespace orilla::app {

namespace {

// The colour order of methodIndex.
constexpr BoundaryMethod kColourOrder[] = {BoundaryMethod::PereaCordero, BoundaryMethod::Oger2006,
                                           BoundaryMethod::Becker2009, BoundaryMethod::Akinci2012};

std::string titleOf(BoundaryMethod method, Reading reading) {
    switch (method) {
        case BoundaryMethod::PereaCordero:
            return reading == Reading::PaperLiteral ? "Perea-Cordero (the paper, literal)"
                                                    : "Perea-Cordero (our reading)";
        case BoundaryMethod::Oger2006: return "Oger 2006 (ghost particles)";
        case BoundaryMethod::Becker2009: return "Becker 2009 (direct forcing)";
        case BoundaryMethod::Akinci2012: return "Akinci 2012 (boundary particles)";
    }
    return enumName(method);
}

}  // namespace

MethodSpec parseMethodSpec(const std::string& spec) {
    MethodSpec m;
    const size_t colon = spec.find(':');
    const std::string method = spec.substr(0, colon);
    const std::string reading =
        colon == std::string::npos ? enumName(Reading::Default) : spec.substr(colon + 1);
    const std::optional<BoundaryMethod> known = enumFromName<BoundaryMethod>(method);
    if (!known)
        throw UsageError("--methods: unknown boundary method '" + method + "' (" +
                         enumNameList<BoundaryMethod>() + "; METHOD:paper_literal for a reading)");
    const std::optional<Reading> read = enumFromName<Reading>(reading);
    if (!read)
        throw UsageError("--methods: unknown reading '" + reading + "' of " + method + " (" +
                         enumNameList<Reading>() + ")");
    m.method = *known;
    m.reading = *read;
    m.label = m.reading == Reading::Default ? method : method + "_" + reading;
    m.title = titleOf(m.method, m.reading);
    return m;
}

std::vector<std::string> splitMethodList(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream list(text);
    for (std::string m; std::getline(list, m, ',');)
        if (!m.empty()) out.push_back(m);
    if (out.empty()) throw UsageError("--methods: an empty list");
    return out;
}

int methodIndex(const MethodSpec& m) {
    const int n = int(std::size(kColourOrder));
    const auto at = std::find(std::begin(kColourOrder), std::end(kColourOrder), m.method);
    const int i = int(at - std::begin(kColourOrder));
    return m.reading == Reading::PaperLiteral ? n + i : i;
}

std::vector<MethodSpec> parseMethodSpecs(const std::vector<std::string>& specs) {
    std::vector<MethodSpec> out;
    for (const std::string& spec : specs) {
        MethodSpec m = parseMethodSpec(spec);
        for (const MethodSpec& other : out)
            if (other.label == m.label) throw UsageError("--methods: " + spec + " is listed twice");
        out.push_back(std::move(m));
    }
    return out;
}

}  // namespace orilla::app
