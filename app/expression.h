// Arithmetic on named values, for the dimensionless mappings of validation cases
// (`"x": "t * sqrt(2 * g / a)"`, `"y": "pressure / (rho0 * g * H)"`): numbers, names, + - * / ^,
// unary minus, parentheses and the functions sqrt, abs, exp, log, min, max. Parsed once (errors
// name the text and the position), evaluated many times with the names bound to values.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace orilla::app {

class Expression {
public:
    Expression() = default;
    // Throws Error "<where>: ..." on a syntax error or a name not in `names`.
    Expression(const std::string& text, const std::vector<std::string>& names, const std::string& where);
    double operator()(const std::map<std::string, double>& values) const;
    const std::string& text() const { return m_text; }
    bool empty() const { return m_code.empty(); }

private:
    // Postfix code: a value, a name, or an operator applied to the stack.
    struct Op {
        enum Kind { Number, Name, Add, Sub, Mul, Div, Pow, Neg, Sqrt, Abs, Exp, Log, Min, Max } kind;
        double value = 0;
        std::string name;
    };
    std::string m_text;
    std::vector<Op> m_code;
    friend struct ExpressionParser;
};

}  // namespace orilla::app
