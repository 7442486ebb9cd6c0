#include "app/methods.h"

#include <algorithm>
#include <iterator>
#include <sstream>

#include "app/cli.h"
#include "sim/core/error.h"

namespace orilla::app {

namespace {

const char* const kKnownMethods[] = {"perea_cordero", "oger2006", "becker2009", "akinci2012"};

std::string titleOf(const std::string& method, const std::string& reading) {
    if (method == "perea_cordero")
        return reading == "paper_literal" ? "Perea-Cordero (the paper, literal)" : "Perea-Cordero (our reading)";
    if (method == "oger2006") return "Oger 2006 (ghost particles)";
    if (method == "becker2009") return "Becker 2009 (direct forcing)";
    if (method == "akinci2012") return "Akinci 2012 (boundary particles)";
    return method;
}

}  // namespace

MethodSpec parseMethodSpec(const std::string& spec) {
    MethodSpec m;
    const size_t colon = spec.find(':');
    m.method = spec.substr(0, colon);
    if (colon != std::string::npos) m.reading = spec.substr(colon + 1);
    if (std::find(std::begin(kKnownMethods), std::end(kKnownMethods), m.method) == std::end(kKnownMethods))
        throw UsageError("--methods: unknown boundary method '" + m.method +
                    "' (akinci2012, perea_cordero, oger2006, becker2009; METHOD:paper_literal for a reading)");
    if (m.reading != "default" && m.reading != "paper_literal")
        throw UsageError("--methods: unknown reading '" + m.reading + "' of " + m.method + " (default, paper_literal)");
    m.label = m.reading == "default" ? m.method : m.method + "_" + m.reading;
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
    const int n = int(std::size(kKnownMethods));
    const auto at = std::find(std::begin(kKnownMethods), std::end(kKnownMethods), m.method);
    const int i = int(at - std::begin(kKnownMethods));
    return m.reading == "paper_literal" ? n + i : i;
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
