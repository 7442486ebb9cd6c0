// Screen-space fluid surface, step 2: a separable bilateral filter of the fluid's eye depth
// [van der Laan, Green & Sainz 2009, "Screen space fluid rendering with curvature flow"; Green 2010,
// "Screen Space Fluid Rendering for Games", GDC]: a Gaussian in screen space whose weights fall off
// with the depth difference, so the particles' bumps are smoothed but silhouettes and fluid in front
// of fluid keep their edges. 0 = no fluid.
uniform sampler2D uDepth;
uniform ivec2 uDirection;
uniform int uRadius;         // pixels
uniform float uDepthFalloff; // 1 / depth difference at which the weight is e^-1 [1/m]
in vec2 vUv;
layout(location = 0) out vec4 outDepth;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    float c = texelFetch(uDepth, p, 0).r;
    if (c <= 0.0) {
        outDepth = vec4(0.0);
        return;
    }
    float sigma = max(0.5 * float(uRadius), 0.5);
    float sum = 0.0, wsum = 0.0;
    for (int i = -uRadius; i <= uRadius; ++i) {
        float s = texelFetch(uDepth, p + i * uDirection, 0).r;
        if (s <= 0.0) continue;
        float r = float(i) / sigma;
        float dz = (s - c) * uDepthFalloff;
        float w = exp(-0.5 * r * r - dz * dz);
        sum += s * w;
        wsum += w;
    }
    outDepth = vec4(sum / wsum, 0.0, 0.0, 1.0);
}
