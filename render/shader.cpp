#include "render/shader.h"

#include <algorithm>

#include "render/gl.h"
#include "sim/core/error.h"

namespace orilla::render {

std::string_view shaderSource(const std::string& name) {
    for (const EmbeddedShader& s : embeddedShaders())
        if (name == s.name) return s.source;
    throw Error("shader '" + name + "' is not embedded in this binary");
}

namespace {

// A stage's text: "#version 430 core", common.glsl, then the file with each line `#include "NAME"`
// replaced by that embedded file (one level; GLSL has no include of its own), `#line` keeping the
// compiler's line numbers those of the file.
std::string stageText(const std::string& file) {
    std::string text = "#version 430 core\n" + std::string(shaderSource("common.glsl")) + "\n#line 1\n";
    const std::string_view source = shaderSource(file);
    int line = 0;
    for (size_t begin = 0; begin < source.size();) {
        const size_t end = std::min(source.find('\n', begin), source.size());
        const std::string_view l = source.substr(begin, end - begin);
        ++line;
        constexpr std::string_view directive = "#include \"";
        if (l.starts_with(directive) && l.size() > directive.size() && l.back() == '"') {
            const std::string name(l.substr(directive.size(), l.size() - directive.size() - 1));
            text += std::string(shaderSource(name)) + "\n#line " + std::to_string(line + 1) + "\n";
        } else {
            text += std::string(l) + "\n";
        }
        begin = end + 1;
    }
    return text;
}

GLuint compile(GLenum stage, const std::string& file) {
    const std::string text = stageText(file);
    const GLuint s = glCreateShader(stage);
    const char* src = text.c_str();
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[4096];
        glGetShaderInfoLog(s, sizeof(log), nullptr, log);
        glDeleteShader(s);
        throw Error("shaders/" + file + ": does not compile:\n" + log);
    }
    return s;
}

GLuint link(const std::vector<GLuint>& stages, const std::string& names) {
    const GLuint program = glCreateProgram();
    for (GLuint s : stages) glAttachShader(program, s);
    glLinkProgram(program);
    for (GLuint s : stages) glDeleteShader(s);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096];
        glGetProgramInfoLog(program, sizeof(log), nullptr, log);
        glDeleteProgram(program);
        throw Error("shaders/" + names + ": do not link:\n" + log);
    }
    return program;
}

}  // namespace

ShaderProgram::ShaderProgram(const std::string& vertexFile, const std::string& fragmentFile)
    : m_program(link({compile(GL_VERTEX_SHADER, vertexFile), compile(GL_FRAGMENT_SHADER, fragmentFile)},
                     vertexFile + " + " + fragmentFile)) {}

ShaderProgram::ShaderProgram(const std::string& computeFile)
    : m_program(link({compile(GL_COMPUTE_SHADER, computeFile)}, computeFile)) {}

ShaderProgram::~ShaderProgram() {
    if (m_program) glDeleteProgram(m_program);
}

int ShaderProgram::uniform(const char* name) const { return glGetUniformLocation(m_program, name); }

}  // namespace orilla::render
