// Shared by every program (prepended after the #version line): the colour map, whose table comes
// from render/colormap.h as a uniform so that it exists once.
uniform vec3 uColormap[9];

vec3 colormap(float f) {
    float s = clamp(f, 0.0, 1.0) * 7.0;
    int i = min(int(s), 7);
    return mix(uColormap[i], uColormap[i + 1], s - float(i));
}
