// The names of a choice enum's values, as scene files and params.json spell them. Each choice enum
// (sim/scene.h) lists its names once, right after it, as EnumNames<E>::list; the parameter table
// (sim/params.cpp), the command-line readers and every printer look them up here, so a name is
// never spelled twice and a string is compared in one place only. Host-side lookups: kernels use
// the enums alone (plain `enum class`, nothing of this in device code).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace orilla {

template <class E>
struct EnumName {
    E value;
    const char* name;
};

// Specialised next to each choice enum:
//     template <> struct EnumNames<E> { using enum E; static constexpr EnumName<E> list[] = {...}; };
// in the order that help and error messages list the choices.
template <class E>
struct EnumNames;

// The name of `e`, or nullptr for a value outside the list (only a cast makes one).
template <class E>
constexpr const char* findName(E e) {
    for (const EnumName<E>& n : EnumNames<E>::list)
        if (n.value == e) return n.name;
    return nullptr;
}

// The name of `e` for messages and reports: "?" for a value outside the list.
template <class E>
constexpr const char* enumName(E e) {
    const char* n = findName(e);
    return n ? n : "?";
}

// "a, b, c": the names in the list's order (messages).
template <class E>
std::string enumNameList() {
    std::string out;
    for (const EnumName<E>& n : EnumNames<E>::list) out += (out.empty() ? "" : ", ") + std::string(n.name);
    return out;
}

// The value named `name`; nothing for a name outside the list.
template <class E>
constexpr std::optional<E> enumFromName(std::string_view name) {
    for (const EnumName<E>& n : EnumNames<E>::list)
        if (name == n.name) return n.value;
    return std::nullopt;
}

}  // namespace orilla
