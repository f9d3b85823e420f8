// The temporal shadow pass, once per pixel (thesis 4.3): a movement-map lookup decides whether moving
// objects can reach the pixel's blocker-search region (Eq. 4.2, 4.3); if not, and last frame's value
// reprojects validly, it is reused; otherwise PCSS runs (every value, when the light moved). The branch is
// what saves the work: under SwiftShader a 2x2 quad whose pixels all reuse skips PCSS's 128 lookups
// (measured: a depth-masked second pass instead saved nothing there, see docs/shadows/temporal.md).
// Tiled refresh on a global clock re-evaluates a few screen tiles per frame and blends them into the
// reused values (amortized), so the blur of repeated bilinear resampling cannot build up (4.3.3).
import { RawShaderMaterial, Texture, Matrix4 } from "three";
import { PcssShadow } from "../pcss";
import { SHADE_GLSL } from "./composite";
import { STATUS } from "./history";
import { REPROJECT_GLSL, Reconstruction } from "./reproject";
import { screenMaterial } from "../common/fullscreen";

export interface RefreshOptions {
  /** tile side, pixels */
  tile: number;
  /** frames until every tile was refreshed once */
  period: number;
  /** weight of the fresh PCSS value in a refreshed pixel */
  blend: number;
}

/** Switches that rebuild the broken variants of Figures 4.6-4.8 and a trail, for tests that show them. */
export interface Ablation {
  /** look up the movement map at level 0 (the hard shadow only): Fig. 4.7's outer-penumbra artifacts */
  hardShadowLookup?: boolean;
  /** never mark values as moving in the history: a moving shadow leaves a trail */
  unmarked?: boolean;
}

const FRAGMENT = (pcss: PcssShadow) => /* glsl */ `
precision highp float;
precision highp int;
${pcss.glsl}
${REPROJECT_GLSL}
uniform sampler2D gPosition;
uniform sampler2D gNormal;
uniform sampler2D movementMap;
uniform int movementMaxLevel;
uniform float refreshSlot;         // clock mod REFRESH_PERIOD
uniform float refreshBlend;
${SHADE_GLSL}
layout(location = 0) out vec2 history;
layout(location = 1) out vec4 color;   // shaded; alpha: the status

#if MOVEMENT
// Whether a set texel of the movement map at a level touches the disk of a radius (texels of level 0)
// around a centre: the texels under the disk's bounding square are fetched, those the disk misses skipped.
bool touchesMovement(int level, vec2 centre, float radius) {
  float texel = exp2(float(level));
  ivec2 last = textureSize(movementMap, level) - 1;
  ivec2 lo = clamp(ivec2(floor((centre - radius) / texel)), ivec2(0), last);
  ivec2 hi = clamp(ivec2(floor((centre + radius) / texel)), ivec2(0), last);
  for (int y = lo.y; y <= hi.y; y++) {
    for (int x = lo.x; x <= hi.x; x++) {
      vec2 corner = vec2(x, y) * texel;
      if (distance(clamp(centre, corner, corner + texel), centre) <= radius &&
          texelFetch(movementMap, ivec2(x, y), level).r > 0.0) return true;
    }
  }
  return false;
}

// Eq. 4.3's level has texels at least as wide as the search window (diameter 2r): a bilinear lookup there
// is conservative but reads up to 4x the window. It only rejects (one tap, most pixels); where it finds
// movement, the texels the window touches one and two levels finer (at most 3x3 and 5x5) decide. Each test
// alone covers every texel the window reaches, so their conjunction is conservative too.
bool movingNearby(vec3 lc) {
  float mapSize = 1.0 / pcssTexel;
#if HARD_SHADOW_LOOKUP
  float radius = 0.0;
#else
  float radius = pcssSearchRadius(lc.z) * mapSize;   // texels of level 0
#endif
  vec2 centre = clamp(lc.xy, 0.0, 1.0) * mapSize;
  int top = radius < 0.5 ? 0 : clamp(int(ceil(log2(2.0 * radius))), 0, movementMaxLevel);   // Eq. 4.3
  if (textureLod(movementMap, centre / mapSize, float(top)).r == 0.0) return false;
  for (int level = max(top - 1, 0); level >= max(top - 2, 0); level--) {
    if (!touchesMovement(level, centre, radius)) return false;
  }
  return true;
}
#endif

// global clock: tile t is due when its slot comes round; neighbouring tiles get different slots. In float
// (exact for these small integers): SwiftShader emulates integer division lane by lane, which cost
// ≈ 5 ms a frame here.
bool refreshDue() {
#if TILED_REFRESH
  vec2 tile = floor(gl_FragCoord.xy * (1.0 / float(REFRESH_TILE)));
  float slot = dot(tile, vec2(5.0, 3.0));
  return slot - float(REFRESH_PERIOD) * floor((slot + 0.5) / float(REFRESH_PERIOD)) == refreshSlot;
#else
  return false;
#endif
}

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 surface = texelFetch(gPosition, pixel, 0);
  if (surface.w <= 0.0) { history = vec2(1.0, 0.0); color = vec4(SKY.rgb, ${STATUS.reused.toFixed(1)}); return; }
  vec3 normal = texelFetch(gNormal, pixel, 0).xyz;   // for shading, and for PCSS where it runs
#if LIGHT_MOVED
  // nothing can be reused: plain PCSS, marked so that nothing is reused next frame either
  float value = pcssShadow(surface.xyz, normal);
  history = vec2(value, -surface.w);
  float status = ${STATUS.recomputed.toFixed(1)};
#else
  // the reuse path touches only the G-buffer, the history and, if something moves, the movement map
#if MOVEMENT
  vec3 lc = pcssLightCoords(surface.xyz);
  bool moving = movingNearby(lc);
#else
  bool moving = false;
#endif
  float value = 1.0;
  bool reused = !moving && reproject(surface.xyz, value);
  bool refresh = reused && refreshDue();
  float status = ${STATUS.reused.toFixed(1)};
  if (!reused || refresh) {
#if MOVEMENT
    float fresh = pcssShadowAt(lc, pcssDepthGradient(lc, normal));   // pcssShadow, its light coordinates reused
#else
    float fresh = pcssShadow(surface.xyz, normal);
#endif
    value = refresh ? mix(value, fresh, refreshBlend) : fresh;
    status = refresh ? ${STATUS.refreshed.toFixed(1)} : ${STATUS.recomputed.toFixed(1)};
  }
#if UNMARKED
  moving = false;
#endif
  history = vec2(value, moving ? -surface.w : surface.w);
#endif
  color = vec4(shade(surface.xyz, normal, value).rgb, status);
}`;

/**
 * Which resolve shader runs this frame. Under SwiftShader both sides of a branch execute (masked) for
 * every 2x2 quad, only loop iterations past the first are skipped, so what a frame does not need is
 * compiled out rather than branched around: the light moved (plain PCSS, no history or movement-map
 * reads: the paper's "set the whole movement map", without paying for the lookups), something is on the
 * moving layer (the movement-map lookup), the camera moved (resampling instead of a 1:1 history read).
 */
export interface ResolveVariant {
  lightMoved: boolean;
  movement: boolean;
  cameraMoved: boolean;
}

/** The uniforms every variant of the resolve pass shares. */
export function resolveUniforms(pcss: PcssShadow, refresh: RefreshOptions | null): Record<string, { value: unknown }> {
  return {
    ...pcss.uniforms,
    gPosition: { value: null as Texture | null },
    gNormal: { value: null as Texture | null },
    movementMap: { value: null as Texture | null },
    movementMaxLevel: { value: 0 },
    historyMap: { value: null as Texture | null },
    previousViewProjection: { value: new Matrix4() },
    depthTolerance: { value: 0.02 },
    sharpEdge: { value: 1 },
    refreshSlot: { value: 0 },
    refreshBlend: { value: refresh?.blend ?? 0 },
    lightPosition: { value: pcss.camera.position },
  };
}

/** The resolve pass in one variant, on `uniforms` (resolveUniforms, shared by the variants). */
export function temporalResolveMaterial(pcss: PcssShadow, uniforms: Record<string, { value: unknown }>,
  reconstruction: Reconstruction, refresh: RefreshOptions | null, ablation: Ablation, variant: ResolveVariant): RawShaderMaterial {
  const material = screenMaterial(FRAGMENT(pcss), {}, {
    RECONSTRUCTION_CATMULL_ROM: Number(reconstruction === "catmull-rom"),
    TILED_REFRESH: Number(refresh !== null),
    REFRESH_TILE: refresh?.tile ?? 1,
    REFRESH_PERIOD: refresh?.period ?? 1,
    HARD_SHADOW_LOOKUP: Number(ablation.hardShadowLookup ?? false),
    UNMARKED: Number(ablation.unmarked ?? false),
    LIGHT_MOVED: Number(variant.lightMoved),
    MOVEMENT: Number(variant.movement),
    CAMERA_MOVED: Number(variant.cameraMoved),
  });
  material.uniforms = uniforms;
  return material;
}
