#include "render/shader.h"

#include "render/gl.h"
#include "sim/core/error.h"

namespace orilla::render {

std::string_view shaderSource(const std::string& name) {
    for (const EmbeddedShader& s : embeddedShaders())
        if (name == s.name) return s.source;
    throw Error("shader '" + name + "' is not embedded in this binary");
}

namespace {

GLuint compile(GLenum stage, const std::string& file) {
    const std::string text = std::string("#version 430 core\n") +
                             std::string(shaderSource("common.glsl")) + "\n#line 1\n" +
                             std::string(shaderSource(file));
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

}  // namespace

ShaderProgram::ShaderProgram(const std::string& vertexFile, const std::string& fragmentFile) {
    const GLuint vs = compile(GL_VERTEX_SHADER, vertexFile);
    const GLuint fs = compile(GL_FRAGMENT_SHADER, fragmentFile);
    m_program = glCreateProgram();
    glAttachShader(m_program, vs);
    glAttachShader(m_program, fs);
    glLinkProgram(m_program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(m_program, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096];
        glGetProgramInfoLog(m_program, sizeof(log), nullptr, log);
        throw Error("shaders/" + vertexFile + " + " + fragmentFile + ": do not link:\n" + log);
    }
}

ShaderProgram::~ShaderProgram() {
    if (m_program) glDeleteProgram(m_program);
}

int ShaderProgram::uniform(const char* name) const { return glGetUniformLocation(m_program, name); }

}  // namespace orilla::render
