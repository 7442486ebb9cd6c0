// The sphere impostors' geometry and shading, shared by the rasterised impostors (impostor.vert,
// impostor.frag) and the compute splats (splat.comp, splat_resolve.frag), which must agree pixel
// for pixel. View space; a sphere of centre c and radius r with |c| > r.

// The quad facing the eye at the sphere's nearest distance D - r, sized to the tangent cone
// there, (D - r) r / sqrt(D^2 - r^2): under perspective it covers the silhouette exactly and every
// point of the sphere lies behind it. Its centre is w near, its corners w near + (+-u +-v) halfSize.
void tangentQuad(vec3 c, float r, out vec3 w, out vec3 u, out vec3 v, out float near, out float halfSize) {
    float d = length(c);
    w = c / d;
    vec3 helper = abs(w.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    u = normalize(cross(helper, w));
    v = cross(w, u);
    near = d - r;
    halfSize = near * r / sqrt(d * d - r * r);
}

// The pixel bounding square [lo, hi] of that quad's projection (pixel coordinates, those of
// gl_FragCoord): every pixel whose centre shows the sphere has its centre in it.
void spriteSquare(vec3 c, float r, mat4 proj, vec2 viewport, out vec2 lo, out vec2 hi) {
    vec3 w, u, v;
    float near, halfSize;
    tangentQuad(c, r, w, u, v, near, halfSize);
    lo = vec2(1e30);
    hi = vec2(-1e30);
    for (int k = 0; k < 4; ++k) {
        vec2 q = vec2(float(k & 1), float(k >> 1)) * 2.0 - 1.0;
        vec4 p = proj * vec4(w * near + (u * q.x + v * q.y) * halfSize, 1.0);
        vec2 px = (p.xy / p.w * 0.5 + 0.5) * viewport;
        lo = min(lo, px);
        hi = max(hi, px);
    }
}

// The eye ray (unit) through a pixel position (gl_FragCoord's convention: centres at + 0.5).
vec3 pixelRay(vec2 pixel, vec2 viewport, mat4 proj) {
    vec2 ndc = pixel / viewport * 2.0 - 1.0;
    return normalize(vec3(ndc.x / proj[0][0], ndc.y / proj[1][1], -1.0));
}

// The eye ray t d (|d| = 1) meets |t d - c| = r at t = d.c -+ sqrt(disc): none where disc < 0.
float rayDisc(vec3 d, vec3 c, float r) {
    float b = dot(d, c);
    return b * b - dot(c, c) + r * r;
}

// Window depth in [0, 1] of a view-space point (gl_FragDepth's).
float windowDepth(vec3 p, mat4 proj) {
    vec4 clip = proj * vec4(p, 1.0);
    return clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
}

// The colour scalar mapped to [0, 1] of the map.
float mappedField(float scalar, vec2 range) {
    return clamp((scalar - range.x) / (range.y - range.x), 0.0, 1.0);
}

// Blinn-Phong with the key light l (unit, view space) at point p of normal n seen along d, with
// the shadow map's light there.
vec3 shadeSphere(vec3 p, vec3 n, vec3 d, vec3 color, vec3 l, float ambient) {
    vec3 h = normalize(l - d);
    float shadow = shadowAt(p, n);
    float diffuse = max(dot(n, l), 0.0) * shadow;
    float specular = pow(max(dot(n, h), 0.0), 48.0) * 0.35 * shadow;
    return color * (ambient + (1.0 - ambient) * diffuse) + vec3(specular);
}
