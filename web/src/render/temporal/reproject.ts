// Reverse reprojection into last frame's history buffer (thesis 4.3.1, 4.3.3), as GLSL. A tap is valid
// when the history holds a static value (positive depth) whose depth matches, within a relative
// tolerance, the depth this surface point had in last frame's view; only valid taps are resampled, so
// values never leak across depth steps. Beyond the paper, taps whose values span more than
// `sharpEdge` are not resampled either: at a hard edge (a contact shadow, a dark wall's foot on lit
// ground, which has no depth step) each resampling would blur a little more, frame after frame (the
// oversmoothing of 4.3.3, Fig. 4.9); recomputing those few pixels keeps the error bounded.

/** How last frame's values are resampled when the camera moved; a still camera reads texels 1:1. */
export type Reconstruction = "bilinear" | "catmull-rom";

export const REPROJECT_GLSL = /* glsl */ `
uniform sampler2D historyMap;       // RG32F: shadow value, signed linear depth
uniform mat4 previousViewProjection;
uniform bool cameraMoved;
uniform float depthTolerance;
uniform float sharpEdge;

bool historyTap(ivec2 texel, float expectedDepth, out float value) {
  ivec2 size = textureSize(historyMap, 0);
  if (any(lessThan(texel, ivec2(0))) || any(greaterThanEqual(texel, size))) return false;
  vec2 h = texelFetch(historyMap, texel, 0).rg;
  value = h.r;
  return h.g > 0.0 && abs(h.g - expectedDepth) <= depthTolerance * expectedDepth;
}

// Taps of another surface (depth test failed) or of moving values are left out and the weights of the
// rest renormalized, so a pixel beside a depth step is reused from its own surface; it is recomputed only
// when less than half the weight remains.
bool historyBilinear(vec2 pixel, float depth, out float value) {
  vec2 f = pixel - 0.5;
  ivec2 base = ivec2(floor(f));
  vec2 t = f - floor(f);
  vec4 weights = vec4((1.0 - t.x) * (1.0 - t.y), t.x * (1.0 - t.y), (1.0 - t.x) * t.y, t.x * t.y);
  float sum = 0.0, total = 0.0, lo = 1.0, hi = 0.0;
  for (int k = 0; k < 4; k++) {
    float v;
    if (historyTap(base + ivec2(k & 1, k >> 1), depth, v)) {
      sum += weights[k] * v;
      total += weights[k];
      lo = min(lo, v);
      hi = max(hi, v);
    }
  }
  if (total < 0.5) return false;
  value = sum / total;
  return hi - lo <= sharpEdge;
}

// Catmull-Rom weights: interpolating (passes through the texels), so values keep their energy frame after frame
vec4 catmullRom(float t) {
  float t2 = t * t, t3 = t2 * t;
  return vec4(-0.5 * t3 + t2 - 0.5 * t, 1.5 * t3 - 2.5 * t2 + 1.0, -1.5 * t3 + 2.0 * t2 + 0.5 * t, 0.5 * t3 - 0.5 * t2);
}

bool historyCatmullRom(vec2 pixel, float depth, out float value) {
  vec2 f = pixel - 0.5;
  ivec2 base = ivec2(floor(f)) - 1;
  vec2 t = f - floor(f);
  vec4 wx = catmullRom(t.x), wy = catmullRom(t.y);
  float sum = 0.0, lo = 1.0, hi = 0.0;
  for (int j = 0; j < 4; j++) {
    float row = 0.0;
    for (int i = 0; i < 4; i++) {
      float v;
      if (!historyTap(base + ivec2(i, j), depth, v)) return false;
      row += wx[i] * v;
      lo = min(lo, v);
      hi = max(hi, v);
    }
    sum += wy[j] * row;
  }
  value = clamp(sum, 0.0, 1.0);   // the negative lobes may overshoot
  return hi - lo <= sharpEdge;
}

// Last frame's shadow value at this surface point, if it can be reused.
bool reproject(vec3 worldPos, out float value) {
  vec4 clip = previousViewProjection * vec4(worldPos, 1.0);
  if (clip.w <= 0.0) return false;
  if (!cameraMoved) return historyTap(ivec2(gl_FragCoord.xy), clip.w, value);
  vec2 pixel = (clip.xy / clip.w * 0.5 + 0.5) * vec2(textureSize(historyMap, 0));
#if RECONSTRUCTION_CATMULL_ROM
  return historyCatmullRom(pixel, clip.w, value);
#else
  return historyBilinear(pixel, clip.w, value);
#endif
}
`;
