// Reverse reprojection into last frame's history buffer (thesis 4.3.1, 4.3.3), as GLSL. A tap is valid
// when the history holds a static value (positive depth) whose depth matches, within a relative
// tolerance, the depth this surface point had in last frame's view; only valid taps are resampled, so
// values never leak across depth steps. Beyond the paper, taps whose values span more than
// `sharpEdge` are not resampled either: at a hard edge (a contact shadow, a dark wall's foot on lit
// ground, which has no depth step) each resampling would blur a little more, frame after frame (the
// oversmoothing of 4.3.3, Fig. 4.9); recomputing those few pixels keeps the error bounded.

/** How last frame's values are resampled when the camera moved; a still camera reads texels 1:1. */
export type Reconstruction = "bilinear" | "catmull-rom";

// CAMERA_MOVED (a define, not a uniform: SwiftShader would run both paths) picks resampling or the 1:1 read.
export const REPROJECT_GLSL = /* glsl */ `
uniform sampler2D historyMap;       // RG32F: shadow value, signed linear depth
uniform mat4 previousViewProjection;
uniform float depthTolerance;       // in (0, 1), so a negative (moving) depth never passes
uniform float sharpEdge;

// Per tap: the history holds a static value of this surface (depth within the tolerance). A moving
// value's depth is negative and a texel without a surface has depth 0, so both fail the one comparison.
bvec4 sameSurface(vec4 depths, float expected) {
  return lessThanEqual(abs(depths - expected), vec4(depthTolerance * expected));
}

bool historyTap(ivec2 texel, float expectedDepth, out float value) {
  vec2 h = texelFetch(historyMap, texel, 0).rg;
  value = h.r;
  return abs(h.g - expectedDepth) <= depthTolerance * expectedDepth;
}

// Taps of another surface (depth test failed), of moving values or outside the history are left out
// and the weights of the rest renormalized, so a pixel beside a depth step is reused from its own
// surface; it is recomputed only when less than half the weight remains. Four fetches, no branches
// per tap: the reuse path is what every reused pixel pays.
bool historyBilinear(vec2 pixel, float depth, out float value) {
  vec2 f = pixel - 0.5;
  vec2 b = floor(f);
  vec2 t = f - b;
  ivec2 last = textureSize(historyMap, 0) - 1;
  ivec2 lo = clamp(ivec2(b), ivec2(0), last), hi = clamp(ivec2(b) + 1, ivec2(0), last);
  vec2 h00 = texelFetch(historyMap, lo, 0).rg, h10 = texelFetch(historyMap, ivec2(hi.x, lo.y), 0).rg;
  vec2 h01 = texelFetch(historyMap, ivec2(lo.x, hi.y), 0).rg, h11 = texelFetch(historyMap, hi, 0).rg;
  vec4 v = vec4(h00.r, h10.r, h01.r, h11.r);
  vec2 inLo = step(vec2(0.0), b), inHi = step(b + 1.0, vec2(last));
  vec4 inside = vec4(inLo.x * inLo.y, inHi.x * inLo.y, inLo.x * inHi.y, inHi.x * inHi.y);
  vec4 valid = inside * vec4(sameSurface(vec4(h00.g, h10.g, h01.g, h11.g), depth));
  vec4 weights = valid * vec4((1.0 - t.x) * (1.0 - t.y), t.x * (1.0 - t.y), (1.0 - t.x) * t.y, t.x * t.y);
  float total = dot(weights, vec4(1.0));
  if (total < 0.5) return false;
  value = dot(weights, v) / total;
  vec4 low = mix(vec4(1.0), v, valid), high = v * valid;   // invalid taps widen nothing
  return max(max(high.x, high.y), max(high.z, high.w)) - min(min(low.x, low.y), min(low.z, low.w)) <= sharpEdge;
}

// Catmull-Rom weights: interpolating (passes through the texels), so values keep their energy frame after frame
vec4 catmullRom(float t) {
  float t2 = t * t, t3 = t2 * t;
  return vec4(-0.5 * t3 + t2 - 0.5 * t, 1.5 * t3 - 2.5 * t2 + 1.0, -1.5 * t3 + 2.0 * t2 + 0.5 * t, 0.5 * t3 - 0.5 * t2);
}

// All 16 taps must lie inside the history, be of this surface and hold static values.
bool historyCatmullRom(vec2 pixel, float depth, out float value) {
  vec2 f = pixel - 0.5;
  ivec2 base = ivec2(floor(f)) - 1;
  if (any(lessThan(base, ivec2(0))) || any(greaterThan(base + 3, textureSize(historyMap, 0) - 1))) return false;
  vec2 t = f - floor(f);
  vec4 wx = catmullRom(t.x), wy = catmullRom(t.y);
  float sum = 0.0, lo = 1.0, hi = 0.0;
  for (int j = 0; j < 4; j++) {
    vec2 h0 = texelFetch(historyMap, base + ivec2(0, j), 0).rg, h1 = texelFetch(historyMap, base + ivec2(1, j), 0).rg;
    vec2 h2 = texelFetch(historyMap, base + ivec2(2, j), 0).rg, h3 = texelFetch(historyMap, base + ivec2(3, j), 0).rg;
    if (!all(sameSurface(vec4(h0.g, h1.g, h2.g, h3.g), depth))) return false;
    vec4 v = vec4(h0.r, h1.r, h2.r, h3.r);
    sum += wy[j] * dot(wx, v);
    lo = min(lo, min(min(v.x, v.y), min(v.z, v.w)));
    hi = max(hi, max(max(v.x, v.y), max(v.z, v.w)));
  }
  value = clamp(sum, 0.0, 1.0);   // the negative lobes may overshoot
  return hi - lo <= sharpEdge;
}

// Last frame's shadow value at this surface point, if it can be reused.
bool reproject(vec3 worldPos, out float value) {
  vec4 clip = previousViewProjection * vec4(worldPos, 1.0);
  if (clip.w <= 0.0) return false;
#if CAMERA_MOVED
  vec2 pixel = (clip.xy / clip.w * 0.5 + 0.5) * vec2(textureSize(historyMap, 0));
#if RECONSTRUCTION_CATMULL_ROM
  return historyCatmullRom(pixel, clip.w, value);
#else
  return historyBilinear(pixel, clip.w, value);
#endif
#else
  return historyTap(ivec2(gl_FragCoord.xy), clip.w, value);   // a still camera: texels 1:1
#endif
}
`;
