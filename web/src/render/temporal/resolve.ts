// The temporal shadow pass, once per pixel (thesis 4.3): one movement-map lookup decides whether moving
// objects can reach the pixel's blocker-search region (Eq. 4.2, 4.3); if not, and last frame's value
// reprojects validly, it is reused; otherwise PCSS runs. The branch is what saves the work: under
// SwiftShader a 2x2 quad whose pixels all reuse skips PCSS's 128 lookups (measured: a depth-masked second
// pass instead saved nothing there, see docs/shadows/temporal.md). Tiled refresh on a global clock
// re-evaluates a few screen tiles per frame and blends them into the reused values (amortized), so the
// blur of repeated bilinear resampling cannot build up (4.3.3).
import { RawShaderMaterial, Texture, Matrix4 } from "three";
import { PcssShadow } from "../pcss";
import { STATUS } from "./history";
import { REPROJECT_GLSL, Reconstruction } from "./reproject";
import { screenMaterial } from "./fullscreen";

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
uniform float movementMaxLevel;
uniform int clock;
uniform float refreshBlend;
layout(location = 0) out vec2 history;
layout(location = 1) out float status;

bool movingNearby(vec3 lc) {
#if HARD_SHADOW_LOOKUP
  float level = 0.0;
#else
  float level = clamp(ceil(log2(2.0 * pcssSearchRadius(lc.z) / pcssTexel)), 0.0, movementMaxLevel);  // Eq. 4.3
#endif
  return textureLod(movementMap, clamp(lc.xy, 0.0, 1.0), level).r > 0.0;
}

// global clock: tile t is due when its slot comes round; neighbouring tiles get different slots
bool refreshDue(ivec2 pixel) {
#if TILED_REFRESH
  ivec2 tile = pixel / REFRESH_TILE;
  return (tile.x * 5 + tile.y * 3) % REFRESH_PERIOD == clock % REFRESH_PERIOD;
#else
  return false;
#endif
}

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec4 surface = texelFetch(gPosition, pixel, 0);
  if (surface.w <= 0.0) { history = vec2(1.0, 0.0); status = ${STATUS.reused.toFixed(1)}; return; }
  vec3 lc = pcssLightCoords(surface.xyz);
  bool moving = movingNearby(lc);
  float value = 1.0;
  bool reused = !moving && reproject(surface.xyz, value);
  bool refresh = reused && refreshDue(pixel);
  status = ${STATUS.reused.toFixed(1)};
  if (!reused || refresh) {
    float fresh = pcssShadowAt(lc, pcssDepthGradient(lc, texelFetch(gNormal, pixel, 0).xyz));
    value = refresh ? mix(value, fresh, refreshBlend) : fresh;
    status = refresh ? ${STATUS.refreshed.toFixed(1)} : ${STATUS.recomputed.toFixed(1)};
  }
#if UNMARKED
  moving = false;
#endif
  history = vec2(value, moving ? -surface.w : surface.w);
}`;

export function temporalResolveMaterial(pcss: PcssShadow, reconstruction: Reconstruction, refresh: RefreshOptions | null,
  ablation: Ablation): RawShaderMaterial {
  const uniforms = {
    ...pcss.uniforms,
    gPosition: { value: null as Texture | null },
    gNormal: { value: null as Texture | null },
    movementMap: { value: null as Texture | null },
    movementMaxLevel: { value: 0 },
    historyMap: { value: null as Texture | null },
    previousViewProjection: { value: new Matrix4() },
    cameraMoved: { value: false },
    depthTolerance: { value: 0.02 },
    sharpEdge: { value: 1 },
    clock: { value: 0 },
    refreshBlend: { value: refresh?.blend ?? 0 },
  };
  return screenMaterial(FRAGMENT(pcss), uniforms, {
    RECONSTRUCTION_CATMULL_ROM: Number(reconstruction === "catmull-rom"),
    TILED_REFRESH: Number(refresh !== null),
    REFRESH_TILE: refresh?.tile ?? 1,
    REFRESH_PERIOD: refresh?.period ?? 1,
    HARD_SHADOW_LOOKUP: Number(ablation.hardShadowLookup ?? false),
    UNMARKED: Number(ablation.unmarked ?? false),
  });
}
