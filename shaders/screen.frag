// The colour map is evaluated per fragment, so the bar shows the map itself, not an interpolation.
in vec4 vColor;
layout(location = 0) out vec4 outColor;
void main() {
    outColor = vColor.a < 0.0 ? vec4(colormap(vColor.r), 1.0) : vColor;
}
