// Fast PCSS by temporal coherence (Schwärzler et al., i3D 2013; thesis chapter 4): PCSS values are kept
// in a history buffer and reused where they reproject validly and the movement map says no moving object
// can reach them; PCSS runs only for the rest. Moving objects are those on MOVING_LAYER (see setMoving).
import { Camera, Matrix4, Object3D, RawShaderMaterial, Scene, Texture, WebGLRenderer } from "three";
import { MOVING_LAYER, PcssOptions, PcssShadow } from "../pcss";
import { FullscreenPass } from "../common/fullscreen";
import { GBuffer } from "../common/gbuffer";
import { Presenter } from "./composite";
import { HistoryBuffers } from "./history";
import { MovementOrder, MovementShadowPass } from "./movementmap";
import { ShadowRenderer } from "./pcssframe";
import { Ablation, RefreshOptions, ResolveVariant, resolveUniforms, temporalResolveMaterial } from "./resolve";
import type { Reconstruction } from "./reproject";

/** 4.3.3: periodic tiled refresh with bilinear reprojection, or Catmull-Rom reprojection alone. */
export type ErrorControl = "tiled-refresh" | "catmull-rom";

export interface TemporalPcssOptions extends PcssOptions {
  errorControl?: ErrorControl;
  refresh?: Partial<RefreshOptions>;
  /** relative depth difference under which a reprojected history value counts as the same surface, in (0, 1) */
  depthTolerance?: number;
  /** the largest spread of shadow values a reprojection filter may resample (reproject.ts) */
  sharpEdge?: number;
  /** only for showing Fig. 4.6's artifacts: "static-first" */
  movementOrder?: MovementOrder;
  /** only for showing Fig. 4.7's artifacts and a trail */
  ablation?: Ablation;
}

export const DEFAULT_REFRESH: RefreshOptions = { tile: 16, period: 32, blend: 0.5 };

/** Put `object` and its descendants on the moving layer (and only there), or back on layer 0. */
export function setMoving(object: Object3D, moving: boolean): void {
  object.traverse((o) => o.layers.set(moving ? MOVING_LAYER : 0));
}

export class TemporalPcss implements ShadowRenderer {
  readonly pcss: PcssShadow;
  readonly gbuffer: GBuffer;
  private readonly movement: MovementShadowPass;
  private readonly history: HistoryBuffers;
  private readonly fullscreen = new FullscreenPass();
  private readonly presenter = new Presenter();
  private readonly uniforms: Record<string, { value: unknown }>;
  /** the resolve pass's variants (ResolveVariant), compiled when first needed, sharing `uniforms` */
  private readonly materials = new Map<string, RawShaderMaterial>();
  private readonly reconstruction: Reconstruction;
  private readonly refresh: RefreshOptions | null;
  private readonly ablation: Ablation;
  private readonly viewProjection = new Matrix4();
  private readonly lightViewProjection = new Matrix4();
  private readonly previousLightViewProjection = new Matrix4();
  private frames = 0;
  private readonly refreshPeriod: number;

  constructor(width: number, height: number, options: TemporalPcssOptions) {
    const { errorControl = "tiled-refresh", depthTolerance = 0.02, sharpEdge = 0.15, movementOrder, ablation = {} } = options;
    if (!(depthTolerance > 0 && depthTolerance < 1)) {
      // the history marks moving values by a negative depth, which must never pass the depth test
      throw new RangeError(`TemporalPcss: depthTolerance must lie in (0, 1), got ${depthTolerance}`);
    }
    this.pcss = new PcssShadow(options);
    this.gbuffer = new GBuffer(width, height);
    this.movement = new MovementShadowPass(this.pcss.mapSize, movementOrder);
    this.history = new HistoryBuffers(width, height);
    const refresh = errorControl === "tiled-refresh" ? { ...DEFAULT_REFRESH, ...options.refresh } : null;
    if (refresh && !(Number.isInteger(refresh.tile) && refresh.tile > 0 && Number.isInteger(refresh.period) && refresh.period > 0)) {
      throw new RangeError(`TemporalPcss: refresh tile and period must be positive integers, got ${refresh.tile}, ${refresh.period}`);
    }
    this.refreshPeriod = refresh?.period ?? 1;
    this.reconstruction = errorControl === "catmull-rom" ? "catmull-rom" : "bilinear";
    this.refresh = refresh;
    this.ablation = ablation;
    const u = this.uniforms = resolveUniforms(this.pcss, refresh);
    u.gPosition.value = this.gbuffer.position;
    u.gNormal.value = this.gbuffer.normal;
    u.movementMap.value = this.movement.movementMap;
    u.movementMaxLevel.value = this.movement.maxLevel;
    u.depthTolerance.value = depthTolerance;
    u.sharpEdge.value = sharpEdge;
  }

  get shadow(): Texture { return this.history.latest; }
  get status(): Texture { return this.history.latestStatus; }

  present(renderer: WebGLRenderer): void { this.presenter.render(renderer, this.history.latestStatus); }

  private material(variant: ResolveVariant): RawShaderMaterial {
    const key = `${+variant.lightMoved}${+variant.movement}${+variant.cameraMoved}`;
    let material = this.materials.get(key);
    if (!material) {
      material = temporalResolveMaterial(this.pcss, this.uniforms, this.reconstruction, this.refresh, this.ablation, variant);
      this.materials.set(key, material);
    }
    return material;
  }

  render(renderer: WebGLRenderer, scene: Scene, camera: Camera): void {
    const { pcss, uniforms: u } = this;
    pcss.update();
    this.lightViewProjection.multiplyMatrices(pcss.camera.projectionMatrix, pcss.camera.matrixWorldInverse);
    const lightMoved = this.frames > 0 && !this.lightViewProjection.equals(this.previousLightViewProjection);
    this.previousLightViewProjection.copy(this.lightViewProjection);
    const movement = this.movement.render(renderer, scene, pcss, lightMoved);
    this.gbuffer.render(renderer, scene, camera);   // updates camera.matrixWorldInverse

    // last frame's view-projection is still in the uniform
    this.viewProjection.multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse);
    const previousViewProjection = u.previousViewProjection.value as Matrix4;
    const cameraMoved = !this.viewProjection.equals(previousViewProjection);
    u.historyMap.value = this.history.previous;
    u.refreshSlot.value = this.frames % this.refreshPeriod;
    // a moved light recomputes everything: neither the movement map nor the camera matter then
    const variant = lightMoved ? { lightMoved, movement: false, cameraMoved: false } : { lightMoved, movement, cameraMoved };
    this.fullscreen.render(renderer, this.material(variant), this.history.current);

    previousViewProjection.copy(this.viewProjection);
    this.history.swap();
    this.frames++;
  }

  setSize(width: number, height: number): void {
    this.gbuffer.setSize(width, height);
    this.history.setSize(width, height);
  }

  dispose(): void {
    [this.pcss, this.gbuffer, this.movement, this.history, this.fullscreen, this.presenter, ...this.materials.values()].forEach((d) => d.dispose());
  }
}
