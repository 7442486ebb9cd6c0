// 2-D overlay geometry (colour bar, text) in pixels, origin top-left.
layout(location = 0) in vec2 aPixel;
layout(location = 1) in vec4 aColor;  // a < 0: colour-mapped, r is the map coordinate
uniform vec2 uViewport;
out vec4 vColor;
void main() {
    vColor = aColor;
    gl_Position = vec4(aPixel.x / uViewport.x * 2.0 - 1.0, 1.0 - aPixel.y / uViewport.y * 2.0, 0.0, 1.0);
}
