// Physically based soft shadows of a rectangular area light for any three.js scene, by adaptive
// light-source sampling (Schwärzler et al., VMV 2012; thesis chapter 3). Per frame:
//   1. a G-buffer of the camera's view (world position, normal);
//   2. shadow maps (linear float depth, one texture-array layer each) from the light's sampling
//      points: adaptively chosen (corner maps, then banding tests per quadtree level, see
//      adaptive/comparison.ts for how failing texels are counted without occlusion queries), or
//      the uniform lattice (289 points: the ground truth), or one map from the centre for PCSS
//      (render/pcss.ts, the single-sample comparison);
//   3. ψ, the occluded fraction of the light per pixel, from the weighted maps.
// Design, knobs and the one deviation from the thesis (saturation): docs/shadows/adaptive.md.
// The result is a screen-space texture (`mask`); adaptive/mask-material.ts lets a three.js
// material's direct light use it. Sizes: `setSize` takes the drawing buffer's size in pixels.
import { Box3, Color, DataTexture, FloatType, NearestFilter, RGBAFormat, Vector2, type Camera, type Object3D, type Scene, type Texture, type WebGLRenderer } from "three";
import { Comparison } from "./adaptive/comparison";
import { Evaluation, type EvaluationMode } from "./adaptive/evaluate";
import { receiverUniforms } from "./adaptive/glsl";
import { AreaLight } from "./adaptive/light";
import { corners, MAX_DEPTH, ROOT, SampleTree, uvOf } from "./adaptive/quadtree";
import type { ComparisonView } from "./adaptive/debug";
import { hideAllBut, ShadowMapArray } from "./adaptive/shadowmaps";
import { subdivide } from "./adaptive/subdivide";
import { readFloats } from "./adaptive/pass";
import { PcssComparison } from "./adaptive/pcss-pass";
import { GBuffer } from "./common/gbuffer";

export { AreaLight } from "./adaptive/light";

/** "pcss": one map from the light's centre, PCSS 64/64 (the single-sample comparison). */
export type Sampling = "adaptive" | "uniform" | "pcss";

export interface AreaShadowSettings {
  /** Shadow map side in texels (read once, when the maps are allocated). */
  mapSize: number;
  /** Comparison target size relative to the view (1: the thesis's setting; lower: fewer maps). */
  comparisonScale: number;
  /** Failing texels a quad may have before it is subdivided (0: the thesis's setting). */
  allowedFailures: number;
  /** Deepest subdivision (4: at most 289 maps). */
  maxDepth: number;
  /** When every quad of a level fails on more than this fraction of the comparison target, go to
   * `maxDepth` without testing the levels below (1 or more: never; the thesis never does). */
  saturation: number;
  /** Depth of the uniform lattice (4: 17 × 17 = 289 maps). */
  uniformDepth: number;
  evaluation: EvaluationMode;
  /** PCF kernel width when evaluating ψ: 1 (none), 2 or 3. */
  pcf: number;
  /** Depth bias and normal offset, in shadow-map texels at the receiver's depth. */
  biasTexels: number;
  normalOffsetTexels: number;
}

const DEFAULT_SETTINGS: AreaShadowSettings = {
  mapSize: 512, comparisonScale: 1, allowedFailures: 0, maxDepth: MAX_DEPTH, saturation: 0.02, uniformDepth: MAX_DEPTH,
  evaluation: "array", pcf: 1, biasTexels: 1.5, normalOffsetTexels: 1,
};

/** A chosen sampling point: (u, v) on the light, its weight, and the depth it entered with. */
export interface SamplePoint {
  u: number;
  v: number;
  depth: number;
  weight: number;
}

export interface ShadowFrame {
  sampling: Sampling;
  maps: number;
  /** Deepest subdivision level reached. */
  depth: number;
  /** Quads that went through the banding test (0 for uniform sampling). */
  tested: number;
  /** Per tested level, each quad's failing texels (empty for uniform sampling). */
  failing: number[][];
  points: SamplePoint[];
}

const CAPACITY = (2 ** MAX_DEPTH + 1) ** 2;
const isMesh = (object: Object3D) => (object as { isMesh?: boolean }).isMesh === true;

export class AreaLightShadows {
  readonly settings: AreaShadowSettings;
  /** What the maps must cover; null: the bounding box of the casting meshes. */
  bounds: Box3 | null = null;
  /** Which objects cast and receive (default: every visible mesh). */
  casts: (object: Object3D) => boolean = isMesh;
  readonly gbuffer = new GBuffer(1, 1);
  readonly comparison: Comparison;
  readonly uniforms = receiverUniforms();
  /** The direct light's shadow term for materials (adaptive/mask-material.ts); follows `mask`. */
  readonly maskUniform: { value: Texture | null } = { value: null };
  /** The sampling points of the last frame, layer by layer. */
  tree = new SampleTree();
  private readonly maps: ShadowMapArray;
  private readonly evaluation: Evaluation;
  private readonly pcss: PcssComparison;
  private readonly table = new DataTexture(new Float32Array(4 * CAPACITY), CAPACITY, 1, RGBAFormat, FloatType);

  constructor(readonly renderer: WebGLRenderer, readonly light = new AreaLight(), settings: Partial<AreaShadowSettings> = {}) {
    this.settings = { ...DEFAULT_SETTINGS, ...settings };
    this.maps = new ShadowMapArray(this.settings.mapSize, CAPACITY);
    this.table.minFilter = this.table.magFilter = NearestFilter;
    this.uniforms.uMaps.value = this.maps.target.texture;
    this.uniforms.uPosition.value = this.gbuffer.position;
    this.uniforms.uNormal.value = this.gbuffer.normal;
    this.uniforms.uSamples.value = this.table;
    this.uniforms.uMapSize.value = this.settings.mapSize;
    this.comparison = new Comparison(this.uniforms);
    this.evaluation = new Evaluation(this.uniforms);
    this.pcss = new PcssComparison(this.uniforms);
  }

  /** The view's size in drawing-buffer pixels (the mask and G-buffer match it). */
  setSize(width: number, height: number): void {
    this.gbuffer.setSize(width, height);
    this.evaluation.setSize(width, height);
  }

  /** ψ per pixel: R the occluded fraction of the light, A 1 where a surface was drawn. */
  get mask(): Texture {
    return this.evaluation.texture;
  }

  /** Render the shadow term for `camera`'s view of `scene`; the renderer's target and clear colour are kept. */
  render(scene: Scene, camera: Camera, sampling: Sampling = "adaptive"): ShadowFrame {
    const { renderer, settings } = this;
    const previousTarget = renderer.getRenderTarget();
    const clearAlpha = renderer.getClearAlpha();
    const clearColor = renderer.getClearColor(new Color());
    this.uniforms.uBias.value = settings.biasTexels;
    this.uniforms.uNormalOffset.value = settings.normalOffsetTexels;
    this.maps.fit(this.light, this.bounds ?? boundsOf(scene, this.casts));
    this.uniforms.uWorldToLight.value.copy(this.maps.worldToLight);
    this.uniforms.uWindow.value.copy(this.maps.window);
    const restore = hideAllBut(scene, this.casts);   // only the receivers in the G-buffer
    this.gbuffer.render(renderer, scene, camera);
    restore();
    const frame = sampling === "pcss" ? this.renderPcss(scene) : this.renderSampled(scene, sampling);
    this.maskUniform.value = this.evaluation.texture;
    renderer.setRenderTarget(previousTarget);
    renderer.setClearColor(clearColor, clearAlpha);
    return frame;
  }

  private renderPcss(scene: Scene): ShadowFrame {
    const { x: x0, y: y0, z: x1, w: y1 } = this.maps.window;
    this.pcss.render(this.renderer, scene, this.light, Math.max(-x0, -y0, x1, y1), this.maps.near, this.maps.far, this.evaluation.result);
    this.tree = new SampleTree();
    return { sampling: "pcss", maps: 1, depth: 0, tested: 0, failing: [], points: [{ u: 0.5, v: 0.5, depth: 0, weight: 1 }] };
  }

  /** Maps from uniform or adaptive sampling points, then ψ from them. */
  private renderSampled(scene: Scene, sampling: Exclude<Sampling, "pcss">): ShadowFrame {
    const { renderer, settings } = this;
    const renderMaps = (tree: SampleTree, layers: number[]) => this.renderMaps(scene, tree, layers);
    let frame: Omit<ShadowFrame, "points" | "maps">;
    let tree: SampleTree;
    if (sampling === "uniform") {
      tree = SampleTree.uniform(settings.uniformDepth);
      renderMaps(tree, tree.points.map((_, layer) => layer));
      frame = { sampling, depth: settings.uniformDepth, tested: 0, failing: [] };
    } else {
      const scale = settings.comparisonScale;
      const width = Math.max(1, Math.round(this.gbuffer.width * scale)), height = Math.max(1, Math.round(this.gbuffer.height * scale));
      this.comparison.setSize(width, height, this.gbuffer.width, this.gbuffer.height);
      const result = subdivide({ renderMaps, countFailing: (families) => this.comparison.countFailing(renderer, families), texels: width * height },
                               settings.maxDepth, settings.allowedFailures, settings.saturation);
      tree = result.tree;
      frame = { sampling, depth: result.depth, tested: result.tested, failing: result.failing };
    }
    this.tree = tree;
    const weights = tree.weights();
    weights.forEach((w, layer) => (this.table.image.data as Float32Array)[4 * layer + 2] = w);
    this.table.needsUpdate = true;
    this.evaluation.render(renderer, tree.points.length, settings.evaluation, settings.pcf);
    const points = tree.points.map((p, layer) => {
      const [u, v] = uvOf(p);
      return { u, v, depth: tree.depths[layer], weight: weights[layer] };
    });
    return { ...frame, maps: tree.points.length, points };
  }

  /** ψ (R) and coverage (A) read back from the GPU, rows bottom-up. */
  readMask(): Float32Array {
    return readFloats(this.renderer, this.evaluation.result, 0, 0, this.gbuffer.width, this.gbuffer.height);
  }

  /** Wait for the GPU: a one-pixel read of the mask (gl.finish does not block in Chromium). */
  sync(): void {
    readFloats(this.renderer, this.evaluation.result, 0, 0, 1, 1);
  }

  /** The root quad's comparison target, colour-coded (thesis Figure 3.6), drawn to the canvas. */
  drawComparison(view: ComparisonView): void {
    view.draw(this.renderer, { layers: corners(ROOT).map((p) => this.tree.layerOf(p)) });
  }

  private renderMaps(scene: Scene, tree: SampleTree, layers: number[]): void {
    const data = this.table.image.data as Float32Array;
    const offsets = layers.map((layer) => {
      const [u, v] = uvOf(tree.points[layer]);
      const offset = this.light.offset(u, v, new Vector2());
      data.set([offset.x, offset.y, 0, 0], 4 * layer);
      return offset;
    });
    this.table.needsUpdate = true;
    this.maps.render(this.renderer, scene, offsets, layers, this.casts);
  }

  dispose(): void {
    [this.gbuffer, this.maps, this.comparison, this.evaluation, this.table, this.pcss].forEach((part) => part.dispose());
  }
}

/** The box around the visible objects that `keep` accepts. */
function boundsOf(scene: Scene, keep: (object: Object3D) => boolean): Box3 {
  const box = new Box3();
  scene.updateMatrixWorld();
  scene.traverseVisible((object) => { if (keep(object)) box.expandByObject(object, true); });
  return box;
}
