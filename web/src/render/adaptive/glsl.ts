// GLSL shared by every pass that tests a camera pixel against the shadow maps (comparison,
// evaluation, accumulation, debug), so the hard shadow test τ_i (thesis eq. 3.1) exists once.
import { Matrix4, Vector4, type Texture } from "three";

/** The uniforms the chunk reads; one object shared by every pass's material. */
export interface ReceiverUniforms {
  [name: string]: { value: unknown };
  uMaps: { value: Texture | null };
  uPosition: { value: Texture | null };
  uNormal: { value: Texture | null };
  uSamples: { value: Texture | null };
  uWorldToLight: { value: Matrix4 };
  uWindow: { value: Vector4 };
  uMapSize: { value: number };
  uBias: { value: number };
  uNormalOffset: { value: number };
}

export function receiverUniforms(): ReceiverUniforms {
  return {
    uMaps: { value: null }, uPosition: { value: null }, uNormal: { value: null }, uSamples: { value: null },
    uWorldToLight: { value: new Matrix4() }, uWindow: { value: new Vector4() },
    uMapSize: { value: 512 }, uBias: { value: 1.5 }, uNormalOffset: { value: 1 },
  };
}

export const FULLSCREEN_VERTEX = /* glsl */ `
out vec2 vUv;
void main() { vUv = uv; gl_Position = vec4(position.xy, 0.0, 1.0); }`;

/**
 * Maps share the light's orientation and one window on the plane at depth 1 of the light frame, so
 * a receiver's depth (distance from the light's plane) is the same in every map and its texel in
 * map i is where the line from sample point s_i through it crosses that plane.
 * The sample table holds per layer (s.x, s.y, weight, unused) in the light's plane.
 */
export const RECEIVER_GLSL = /* glsl */ `
precision highp float;
precision highp sampler2DArray;
uniform sampler2DArray uMaps;
uniform sampler2D uPosition;
uniform sampler2D uNormal;
uniform sampler2D uSamples;
uniform mat4 uWorldToLight;
uniform vec4 uWindow;
uniform float uMapSize;
uniform float uBias;
uniform float uNormalOffset;

struct Receiver { vec3 p; vec3 n; float depth; vec2 texel; vec2 gradient; bool valid; };

// The G-buffer at a texel of the camera's view, in the light frame; depth and bias precomputed.
Receiver receiverAt(ivec2 pixel) {
  Receiver r;
  vec4 position = texelFetch(uPosition, pixel, 0);
  r.valid = position.w > 0.0;   // w: linear view depth, 0 where no surface was drawn
  r.n = normalize(mat3(uWorldToLight) * texelFetch(uNormal, pixel, 0).xyz);
  r.p = (uWorldToLight * vec4(position.xyz, 1.0)).xyz;
  // a map texel's footprint at this depth (the window need not be square)
  r.texel = (uWindow.zw - uWindow.xy) / uMapSize * max(-r.p.z, 1e-6);
  // the receiver plane's depth change per unit of footprint, seen from the light's centre: a map
  // texel holds the depth at its centre, up to half a texel away, and PCF taps lie further off
  r.gradient = r.n.xy / max(abs(dot(r.n, vec3(r.p.xy / -r.p.z, -1.0))), 0.125);
  float texel = min(r.texel.x, r.texel.y);
  r.p += r.n * uNormalOffset * texel;
  r.depth = -r.p.z - uBias * texel - 0.5 * dot(r.texel, abs(r.gradient));
  return r;
}

vec4 sampleEntry(int layer) { return texelFetch(uSamples, ivec2(layer, 0), 0); }

// τ_i: 1 where sample point s (light plane) does not see the receiver; k × k PCF when k > 1.
float hardShadow(Receiver r, vec2 s, int layer, int k) {
  if (dot(r.n, vec3(s, 0.0) - r.p) <= 0.0) return 1.0; // the surface faces away from this point
  vec2 onWindow = s + (r.p.xy - s) / -r.p.z;
  vec2 uv = (onWindow - uWindow.xy) / (uWindow.zw - uWindow.xy);
  if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 0.0;
  if (k == 1) { // no PCF: one lookup, the common case, kept free of the kernel loop
    float stored = texture(uMaps, vec3(uv, float(layer))).r;
    return (stored > 0.0 && stored < r.depth) ? 1.0 : 0.0; // 0: nothing drawn there
  }
  float shadow = 0.0;
  float start = -0.5 * float(k - 1);
  for (int y = 0; y < k; y++) {
    for (int x = 0; x < k; x++) {
      vec2 tap = vec2(x, y) + start;
      float stored = texture(uMaps, vec3(uv + tap / uMapSize, float(layer))).r;
      float depth = r.depth + dot(tap * r.texel, r.gradient); // the plane's depth under this tap
      shadow += (stored > 0.0 && stored < depth) ? 1.0 : 0.0;
    }
  }
  return shadow / float(k * k);
}

// τ of the map in a layer, its sampling point read from the sample table.
float shadowOf(Receiver r, int layer, int k) { return hardShadow(r, sampleEntry(layer).xy, layer, k); }
`;
