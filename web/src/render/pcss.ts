/**
 * Percentage-closer soft shadows (PCSS) of a square area light, for any three.js scene: the baseline of
 * thesis chapter 4 (Eq. 4.1 and 4.2, after the NVIDIA white paper "Integrating Realistic Soft Shadows
 * into Your Game Engine") and the single-sample comparison of the adaptive renderer.
 *
 * API (stable):
 *   const pcss = new PcssShadow({ lightRadius: 2 });   // 64 blocker + 64 filter samples, 1024² map
 *   pcss.camera.position.copy(lightCentre); pcss.camera.lookAt(target);  // the light's axis
 *   pcss.render(renderer, scene);           // linear-depth shadow map of every visible object from the
 *                                           // light centre (layers 0 and MOVING_LAYER)
 *   new RawShaderMaterial({ glslVersion: GLSL3, uniforms: { ...pcss.uniforms, ... },
 *     fragmentShader: `precision highp float; ${pcss.glsl} ... pcssShadow(worldPos, worldNormal) ...` });
 *
 * `pcss.glsl` declares the uniforms in `pcss.uniforms` and defines
 *   vec3  pcssLightCoords(vec3 worldPos)   (shadow-map uv, linear depth from the light centre)
 *   float pcssSearchRadius(float zReceiver) blocker-search radius in uv, Eq. 4.2
 *   float pcssShadow(vec3 worldPos, vec3 worldNormal)  visibility: 1 lit, 0 umbra
 * Call `pcss.update()` (render() does) after moving the light so the uniforms follow the camera.
 * `PCSS_DEPTH_VERTEX` is the depth pass's vertex shader, for passes that render the same map with more
 * outputs (the temporal renderer's movement map). The light's plane is its camera's near plane.
 */
import {
  Camera, ClampToEdgeWrapping, DoubleSide, FloatType, GLSL3, Material, Matrix4, NearestFilter, PerspectiveCamera, RawShaderMaterial,
  RedFormat, Scene, Texture, Vector2, WebGLRenderTarget, WebGLRenderer,
} from "three";

/** Objects on this layer (and not on layer 0) are the moving ones of the temporal renderer. */
export const MOVING_LAYER = 1;

export interface PcssOptions {
  /** half the side of the square light, world units */
  lightRadius: number;
  /** shadow-map resolution w_SM */
  mapSize?: number;
  blockerSamples?: number;
  filterSamples?: number;
  /** the light camera's full vertical (= horizontal) field of view, degrees */
  fov?: number;
  near?: number;
  far?: number;
}

/** Linear depth cleared into texels no object covers: beyond any receiver. */
export const FAR_DEPTH = 1e9;

/** N points spread evenly over the unit disk (a Vogel spiral): fixed, so a pixel's PCSS value is too. */
export function diskSamples(n: number): Vector2[] {
  const golden = Math.PI * (3 - Math.sqrt(5));
  return Array.from({ length: n }, (_, i) => {
    const r = Math.sqrt((i + 0.5) / n);
    return new Vector2(r * Math.cos(i * golden), r * Math.sin(i * golden));
  });
}

export const PCSS_DEPTH_VERTEX = /* glsl */ `
precision highp float;
uniform mat4 modelViewMatrix;
uniform mat4 projectionMatrix;
in vec3 position;
out float vLightDepth;
void main() {
  vec4 view = modelViewMatrix * vec4(position, 1.0);
  vLightDepth = -view.z;
  gl_Position = projectionMatrix * view;
}`;

const DEPTH_FRAGMENT = /* glsl */ `
precision highp float;
in float vLightDepth;
layout(location = 0) out float depth;
void main() { depth = vLightDepth; }`;

function pcssGlsl(blockerSamples: number, filterSamples: number): string {
  return /* glsl */ `
#define PCSS_BLOCKER_SAMPLES ${blockerSamples}
#define PCSS_FILTER_SAMPLES ${filterSamples}
uniform sampler2D pcssDepthMap;      // linear depth from the light centre, nearest filtering
uniform mat4 pcssLightView;
uniform mat4 pcssLightProj;
uniform float pcssLightSizeUV;       // w_light: the light's half side, in uv of the near plane
uniform float pcssNear;
uniform float pcssTanHalfFov;
uniform float pcssTexel;             // 1 / w_SM
uniform vec2 pcssBlockerDisk[PCSS_BLOCKER_SAMPLES];
uniform vec2 pcssFilterDisk[PCSS_FILTER_SAMPLES];

vec3 pcssLightCoords(vec3 worldPos) {
  vec4 view = pcssLightView * vec4(worldPos, 1.0);
  vec4 clip = pcssLightProj * view;
  return vec3(clip.xy / clip.w * 0.5 + 0.5, -view.z);
}

float pcssSearchRadius(float zReceiver) {
  return pcssLightSizeUV * (zReceiver - pcssNear) / zReceiver;
}

// Receiver-plane depth gradient (depth per uv): a wide kernel on a plane tilted to the light would
// otherwise find the plane itself as a blocker.
vec2 pcssDepthGradient(vec3 lc, vec3 worldNormal) {
  vec3 n = mat3(pcssLightView) * worldNormal;
  vec3 ray = vec3((lc.xy * 2.0 - 1.0) * pcssTanHalfFov, -1.0);
  float facing = dot(n, ray);
  if (facing > -0.05 * length(ray)) return vec2(0.0);   // grazing or facing away: no plane to follow
  return -lc.z * 2.0 * pcssTanHalfFov * n.xy / facing;
}

bool pcssOccluded(vec2 uv, vec2 offset, float zReceiver, vec2 gradient, float bias, out float depth) {
  depth = textureLod(pcssDepthMap, uv + offset, 0.0).r;
  return depth < zReceiver + dot(gradient, offset) - bias;
}

float pcssShadowAt(vec3 lc, vec2 gradient) {
  vec2 uv = lc.xy;
  float zr = lc.z;
  if (zr <= pcssNear || any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
  float bias = 0.002 * zr + length(gradient) * pcssTexel;
  float searchRadius = pcssSearchRadius(zr);
  float blockerSum = 0.0;
  float blockers = 0.0;
  float depth;
  for (int i = 0; i < PCSS_BLOCKER_SAMPLES; i++) {
    if (pcssOccluded(uv, pcssBlockerDisk[i] * searchRadius, zr, gradient, bias, depth)) {
      blockerSum += depth;
      blockers += 1.0;
    }
  }
  if (blockers == 0.0) return 1.0;
  float zAvg = blockerSum / blockers;
  // Eq. 4.1 at the receiver, as a filter radius in uv (similar triangles through the near plane)
  float filterRadius = pcssLightSizeUV * (zr - zAvg) / zAvg * pcssNear / zr;
  float lit = 0.0;
  for (int i = 0; i < PCSS_FILTER_SAMPLES; i++) {
    if (!pcssOccluded(uv, pcssFilterDisk[i] * filterRadius, zr, gradient, bias, depth)) lit += 1.0;
  }
  return lit / float(PCSS_FILTER_SAMPLES);
}

float pcssShadow(vec3 worldPos, vec3 worldNormal) {
  vec3 lc = pcssLightCoords(worldPos);
  return pcssShadowAt(lc, pcssDepthGradient(lc, worldNormal));
}
`;
}

export class PcssShadow {
  readonly camera: PerspectiveCamera;
  readonly mapSize: number;
  readonly lightRadius: number;
  readonly glsl: string;
  readonly uniforms: {
    pcssDepthMap: { value: Texture | null };
    pcssLightView: { value: Matrix4 };
    pcssLightProj: { value: Matrix4 };
    pcssLightSizeUV: { value: number };
    pcssNear: { value: number };
    pcssTanHalfFov: { value: number };
    pcssTexel: { value: number };
    pcssBlockerDisk: { value: Vector2[] };
    pcssFilterDisk: { value: Vector2[] };
  };
  /** the linear-depth material of the shadow pass (both faces, so open meshes cast too) */
  readonly depthMaterial = new RawShaderMaterial({
    glslVersion: GLSL3, vertexShader: PCSS_DEPTH_VERTEX, fragmentShader: DEPTH_FRAGMENT, side: DoubleSide,
  });
  private target: WebGLRenderTarget | null = null;

  constructor(options: PcssOptions) {
    const { lightRadius, mapSize = 1024, blockerSamples = 64, filterSamples = 64, fov = 60, near = 1, far = 500 } = options;
    this.lightRadius = lightRadius;
    this.mapSize = mapSize;
    this.camera = new PerspectiveCamera(fov, 1, near, far);
    this.camera.layers.enable(MOVING_LAYER);
    this.glsl = pcssGlsl(blockerSamples, filterSamples);
    this.uniforms = {
      pcssDepthMap: { value: null },
      pcssLightView: { value: new Matrix4() },
      pcssLightProj: { value: new Matrix4() },
      pcssLightSizeUV: { value: 0 },
      pcssNear: { value: near },
      pcssTanHalfFov: { value: 0 },
      pcssTexel: { value: 1 / mapSize },
      pcssBlockerDisk: { value: diskSamples(blockerSamples) },
      pcssFilterDisk: { value: diskSamples(filterSamples) },
    };
    this.update();
  }

  /** Sync the uniforms with the light camera (its pose, field of view, near plane). */
  update(): void {
    const { camera, uniforms } = this;
    camera.updateMatrixWorld();
    camera.updateProjectionMatrix();
    const tanHalf = Math.tan((camera.fov * Math.PI) / 360);
    uniforms.pcssLightView.value.copy(camera.matrixWorldInverse);
    uniforms.pcssLightProj.value.copy(camera.projectionMatrix);
    uniforms.pcssNear.value = camera.near;
    uniforms.pcssTanHalfFov.value = tanHalf;
    // the near plane spans 2·near·tan(fov/2) world units across the map's unit uv
    uniforms.pcssLightSizeUV.value = this.lightRadius / (2 * camera.near * tanHalf);
  }

  /** Render the linear-depth shadow map of `scene` and point the uniforms at it. */
  render(renderer: WebGLRenderer, scene: Scene): void {
    this.update();
    this.target ??= createDepthTarget(this.mapSize);
    renderer.setRenderTarget(this.target);
    clearAttachments(renderer, [FAR_DEPTH]);
    renderWithMaterial(renderer, scene, this.camera, this.depthMaterial);
    this.uniforms.pcssDepthMap.value = this.target.texture;
  }

  dispose(): void {
    this.target?.dispose();
    this.depthMaterial.dispose();
  }
}

/** A float render target (R32F, nearest, clamped) with a depth buffer: the shadow map's layout. */
export function createDepthTarget(size: number, count = 1): WebGLRenderTarget {
  return new WebGLRenderTarget(size, size, {
    count, type: FloatType, format: RedFormat, minFilter: NearestFilter, magFilter: NearestFilter,
    wrapS: ClampToEdgeWrapping, wrapT: ClampToEdgeWrapping, generateMipmaps: false, depthBuffer: true,
  });
}

/**
 * Clear the bound target: colour attachment i to values[i] (the linear depth map to "far", a movement map
 * to 0 or 1), and its depth buffer. Raw clears, since three's clear colour is colour-managed.
 */
export function clearAttachments(renderer: WebGLRenderer, values: readonly number[]): void {
  const gl = renderer.getContext() as WebGL2RenderingContext;
  renderer.state.buffers.color.setMask(true);
  values.forEach((v, i) => gl.clearBufferfv(gl.COLOR, i, [v, v, v, v]));
  renderer.clear(false, true, false);
}

/**
 * Draw the objects of `scene` that `camera` sees (by layers) with one material into the bound target,
 * without clearing it: the scene's background (which three would clear with) is held back meanwhile.
 */
export function renderWithMaterial(renderer: WebGLRenderer, scene: Scene, camera: Camera, material: Material): void {
  const { autoClear } = renderer;
  const { background, overrideMaterial } = scene;
  renderer.autoClear = false;
  scene.background = null;
  scene.overrideMaterial = material;
  renderer.render(scene, camera);
  scene.background = background;
  scene.overrideMaterial = overrideMaterial;
  renderer.autoClear = autoClear;
}
