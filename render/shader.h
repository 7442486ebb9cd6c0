// GLSL programs from the shaders embedded in the binary (render/embed_shaders.cmake). Compile and
// link errors name the shader file.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace orilla::render {

struct EmbeddedShader {
    const char* name;
    const char* source;
};
const std::vector<EmbeddedShader>& embeddedShaders();
std::string_view shaderSource(const std::string& name);  // throws Error when not embedded

class ShaderProgram {
public:
    // "#version 430 core" + common.glsl + the stage's file (its `#include "NAME"` lines expanded),
    // for each stage: a vertex and a fragment shader, or one compute shader.
    ShaderProgram(const std::string& vertexFile, const std::string& fragmentFile);
    explicit ShaderProgram(const std::string& computeFile);
    ~ShaderProgram();
    ShaderProgram(const ShaderProgram&) = delete;
    ShaderProgram& operator=(const ShaderProgram&) = delete;

    unsigned id() const { return m_program; }
    int uniform(const char* name) const;  // -1 when the linker removed it

private:
    unsigned m_program = 0;
};

}  // namespace orilla::render
