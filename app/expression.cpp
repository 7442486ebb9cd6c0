#include "app/expression.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "sim/core/error.h"

namespace orilla::app {

// Recursive descent over the grammar
//   sum := product (('+' | '-') product)*     product := unary (('*' | '/') unary)*
//   unary := '-' unary | power                 power := atom ('^' unary)?
// so that -2^2 = -(2^2) and 2^-1 = 0.5, as in mathematics.
//   atom := number | name | name '(' sum (',' sum)* ')' | '(' sum ')'
struct ExpressionParser {
    const std::string& s;
    const std::vector<std::string>& names;
    const std::string& where;
    std::vector<Expression::Op>& code;
    size_t pos = 0;

    [[noreturn]] void fail(const std::string& what) const {
        throw Error(where + ": '" + s + "' at character " + std::to_string(pos + 1) + ": " + what);
    }
    void skip() {
        while (pos < s.size() && std::isspace(static_cast<unsigned char>(s[pos]))) ++pos;
    }
    bool accept(char c) {
        skip();
        if (pos < s.size() && s[pos] == c) return ++pos, true;
        return false;
    }
    void emit(Expression::Op::Kind k) { code.push_back({k, 0, {}}); }

    void sum() {
        product();
        for (;;) {
            if (accept('+')) product(), emit(Expression::Op::Add);
            else if (accept('-')) product(), emit(Expression::Op::Sub);
            else return;
        }
    }
    void product() {
        unary();
        for (;;) {
            if (accept('*')) unary(), emit(Expression::Op::Mul);
            else if (accept('/')) unary(), emit(Expression::Op::Div);
            else return;
        }
    }
    void unary() {
        if (accept('-')) return unary(), emit(Expression::Op::Neg);
        power();
    }
    void power() {
        atom();
        if (accept('^')) unary(), emit(Expression::Op::Pow);  // right-associative
    }
    void atom() {
        skip();
        if (pos >= s.size()) fail("expected a number, a name or '('");
        if (accept('(')) {
            sum();
            if (!accept(')')) fail("expected ')'");
            return;
        }
        const char c = s[pos];
        if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
            const char* begin = s.c_str() + pos;
            char* end = nullptr;
            const double v = std::strtod(begin, &end);
            if (end == begin) fail("not a number");
            pos += size_t(end - begin);
            code.push_back({Expression::Op::Number, v, {}});
            return;
        }
        if (!(std::isalpha(static_cast<unsigned char>(c)) || c == '_')) fail("unexpected character");
        const size_t start = pos;
        while (pos < s.size() && (std::isalnum(static_cast<unsigned char>(s[pos])) || s[pos] == '_')) ++pos;
        const std::string name = s.substr(start, pos - start);
        if (accept('(')) return call(name);
        if (std::find(names.begin(), names.end(), name) == names.end()) {
            std::string known;
            for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
            pos = start;
            fail("unknown name '" + name + "' (known: " + known + ")");
        }
        code.push_back({Expression::Op::Name, 0, name});
    }
    void call(const std::string& f) {
        using K = Expression::Op::Kind;
        struct Fn { const char* name; K kind; int args; };
        static const Fn fns[] = {{"sqrt", K::Sqrt, 1}, {"abs", K::Abs, 1}, {"exp", K::Exp, 1},
                                 {"log", K::Log, 1},   {"min", K::Min, 2}, {"max", K::Max, 2}};
        const Fn* fn = nullptr;
        for (const Fn& x : fns)
            if (f == x.name) fn = &x;
        if (!fn) fail("unknown function '" + f + "' (sqrt, abs, exp, log, min, max)");
        int args = 0;
        do sum(), ++args;
        while (accept(','));
        if (!accept(')')) fail("expected ')' after the arguments of " + f);
        if (args != fn->args) fail(f + " takes " + std::to_string(fn->args) + " argument(s)");
        emit(fn->kind);
    }
};

Expression::Expression(const std::string& text, const std::vector<std::string>& names, const std::string& where)
    : m_text(text) {
    ExpressionParser p{text, names, where, m_code};
    p.sum();
    p.skip();
    if (p.pos != text.size()) p.fail("unexpected text after the expression");
}

double Expression::operator()(const std::map<std::string, double>& values) const {
    std::vector<double> st;
    st.reserve(m_code.size());
    auto pop = [&] {
        const double v = st.back();
        st.pop_back();
        return v;
    };
    for (const Op& op : m_code) {
        if (op.kind == Op::Number) { st.push_back(op.value); continue; }
        if (op.kind == Op::Name) {
            const auto it = values.find(op.name);
            if (it == values.end()) throw Error("expression '" + m_text + "': no value for '" + op.name + "'");
            st.push_back(it->second);
            continue;
        }
        const bool binary = op.kind == Op::Add || op.kind == Op::Sub || op.kind == Op::Mul ||
                            op.kind == Op::Div || op.kind == Op::Pow || op.kind == Op::Min || op.kind == Op::Max;
        const double b = pop(), a = binary ? pop() : 0.0;
        switch (op.kind) {
            case Op::Add: st.push_back(a + b); break;
            case Op::Sub: st.push_back(a - b); break;
            case Op::Mul: st.push_back(a * b); break;
            case Op::Div: st.push_back(a / b); break;
            case Op::Pow: st.push_back(std::pow(a, b)); break;
            case Op::Min: st.push_back(std::min(a, b)); break;
            case Op::Max: st.push_back(std::max(a, b)); break;
            case Op::Neg: st.push_back(-b); break;
            case Op::Sqrt: st.push_back(std::sqrt(b)); break;
            case Op::Abs: st.push_back(std::fabs(b)); break;
            case Op::Exp: st.push_back(std::exp(b)); break;
            case Op::Log: st.push_back(std::log(b)); break;
            default: break;
        }
    }
    return st.empty() ? NAN : st.back();
}

}  // namespace orilla::app
