// The shadow pass of the temporal renderer (thesis 4.3.2, Fig. 4.5): the PCSS linear-depth map and, beside
// it as a second render target, the 8-bit movement map. Moving objects are drawn first into both; then the
// movement map is released as a draw buffer and the static objects follow, so a static object in front
// of a moving one (seen from the light) cannot hide it from the map (Fig. 4.6). The map's mipmaps let one
// bilinear lookup, refined by a few texel fetches where it finds movement, answer "is anything moving
// within the blocker-search radius?" (Eq. 4.3, Fig. 4.7).
// When nothing is on the moving layer, or the light moved (every value is recomputed anyway), the map is
// not needed: PCSS's own depth pass runs instead, and no mipmaps are built. With nothing moving and the
// light where it was, even that map is last frame's: static objects do not move (the premise of the whole
// renderer, MOVING_LAYER), so it is kept instead of being drawn again. For the same reason, while the light
// stays, a frame with movers redraws only the texels they cover now or covered last frame (their bounding
// boxes projected: a scissor rectangle); the rest of last frame's map is what a full pass would draw.
import {
  Box2, Box3, Camera, GLSL3, LinearFilter, LinearMipmapNearestFilter, Matrix4, Mesh, Object3D, RawShaderMaterial,
  RedFormat, Scene, Texture, UnsignedByteType, Vector2, Vector4, WebGLRenderTarget, WebGLRenderer, DoubleSide,
} from "three";
import {
  FAR_DEPTH, MOVING_LAYER, PCSS_DEPTH_VERTEX, PcssShadow, clearAttachments, createDepthTarget, renderWithMaterial,
} from "../pcss";

const FRAGMENT = /* glsl */ `
precision highp float;
uniform float moving;
in float vLightDepth;
layout(location = 0) out float depth;
layout(location = 1) out float movement;
void main() {
  depth = vLightDepth;
  movement = moving;
}`;

/** The paper's order, or the one of Fig. 4.6 that it fixes (static first, all depth-tested into both). */
export type MovementOrder = "moving-first" | "static-first";

/** Whether any visible object of `scene` is on the moving layer. */
function hasMovers(scene: Scene): boolean {
  let found = false;
  scene.traverseVisible((o: Object3D) => { found ||= o.layers.isEnabled(MOVING_LAYER); });
  return found;
}

/** An object's bounding box in its own frame: its own (instanced, skinned, batched meshes) or its geometry's. */
function localBounds(o: Object3D): Box3 | null {
  const own = o as Object3D & { boundingBox?: Box3 | null; computeBoundingBox?: () => void };
  if (own.computeBoundingBox) {
    own.computeBoundingBox();
    return own.boundingBox ?? null;
  }
  const geometry = (o as Mesh).geometry;
  if (!geometry) return null;   // draws nothing
  if (!geometry.boundingBox) geometry.computeBoundingBox();
  return geometry.boundingBox;
}

/**
 * The texels of a `size`² map from `camera` that the visible moving objects of `scene` cover (each one's
 * bounding box projected: the hull of its corners), padded by a texel; null when one reaches behind the
 * light. Their world matrices must be current.
 */
function moverFootprint(scene: Scene, camera: Camera, size: number): Box2 | null {
  const viewProjection = new Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse);
  const footprint = new Box2(), bounds = new Box3(), corner = new Vector4(), texel = new Vector2();
  let behind = false;
  scene.traverseVisible((o: Object3D) => {
    const local = o.layers.isEnabled(MOVING_LAYER) ? localBounds(o) : null;
    if (!local) return;
    bounds.copy(local).applyMatrix4(o.matrixWorld);
    for (let i = 0; i < 8; i++) {
      corner.set(i & 1 ? bounds.max.x : bounds.min.x, i & 2 ? bounds.max.y : bounds.min.y, i & 4 ? bounds.max.z : bounds.min.z, 1)
        .applyMatrix4(viewProjection);
      if (corner.w <= 0) behind = true;
      footprint.expandByPoint(texel.set(corner.x / corner.w, corner.y / corner.w).multiplyScalar(0.5).addScalar(0.5).multiplyScalar(size));
    }
  });
  if (behind) return null;
  footprint.min.floor().subScalar(1);
  footprint.max.ceil().addScalar(1);
  return footprint;
}

export class MovementShadowPass {
  readonly target: WebGLRenderTarget;
  /** PCSS's own map holds the static scene from the current light pose */
  private staticMapCurrent = false;
  /** this.target holds the whole scene from the current light pose, the movers within `moverTexels` */
  private moverMapCurrent = false;
  private readonly moverTexels = new Box2();
  private readonly material = new RawShaderMaterial({
    glslVersion: GLSL3, vertexShader: PCSS_DEPTH_VERTEX, fragmentShader: FRAGMENT, side: DoubleSide,
    uniforms: { moving: { value: 1 } },
  });

  constructor(mapSize: number, private readonly order: MovementOrder = "moving-first") {
    this.target = createDepthTarget(mapSize, 2);
    const movement = this.target.textures[1];
    movement.type = UnsignedByteType;
    movement.format = RedFormat;
    movement.minFilter = LinearMipmapNearestFilter;
    movement.magFilter = LinearFilter;
    movement.generateMipmaps = true;
  }

  get depthMap(): Texture { return this.target.textures[0]; }
  get movementMap(): Texture { return this.target.textures[1]; }
  /** the coarsest mip level of the movement map */
  get maxLevel(): number { return Math.log2(this.target.width); }

  /**
   * Render the depth map from `pcss`'s light camera (and point its uniforms at it), with the movement map
   * unless `lightMoved`. Returns whether the movement map was built (something is on the moving layer);
   * if not, the depth map is PCSS's own, rendered as the baseline renders it (or kept from last frame).
   */
  render(renderer: WebGLRenderer, scene: Scene, pcss: PcssShadow, lightMoved: boolean): boolean {
    const movers = hasMovers(scene);
    if (lightMoved || !movers) {
      if (lightMoved || !this.staticMapCurrent) pcss.render(renderer, scene);
      else pcss.update();   // the uniforms still point at PCSS's map
      this.staticMapCurrent = !movers;
      this.moverMapCurrent = false;
      return false;
    }
    this.staticMapCurrent = false;
    pcss.update();
    scene.updateMatrixWorld();
    this.scissorToMovers(scene, pcss.camera);
    const gl = renderer.getContext() as WebGL2RenderingContext;
    renderer.setRenderTarget(this.target);
    clearAttachments(renderer, [FAR_DEPTH, 0]);
    const phases = this.order === "moving-first"
      ? [{ layer: MOVING_LAYER, moving: 1, release: false }, { layer: 0, moving: 0, release: true }]
      : [{ layer: 0, moving: 0, release: false }, { layer: MOVING_LAYER, moving: 1, release: false }];
    const camera = pcss.camera;
    const mask = camera.layers.mask;
    phases.forEach(({ layer, moving, release }, i) => {
      const last = i === phases.length - 1;
      camera.layers.set(layer);
      this.material.uniforms.moving.value = moving;
      this.movementMap.mipmapsAutoUpdate = last;    // mipmaps once, after the last phase
      renderer.setRenderTarget(this.target);
      if (release) gl.drawBuffers([gl.COLOR_ATTACHMENT0, gl.NONE]);
      renderWithMaterial(renderer, scene, camera, this.material);
      // three caches the draw buffers per framebuffer: restore what it believes is bound
      if (release) gl.drawBuffers([gl.COLOR_ATTACHMENT0, gl.COLOR_ATTACHMENT1]);
    });
    camera.layers.mask = mask;
    this.target.scissorTest = false;
    this.moverMapCurrent = true;
    pcss.uniforms.pcssDepthMap.value = this.depthMap;
    return true;
  }

  /** Limit this frame's pass to the texels the movers cover now or covered last frame, if the rest is current. */
  private scissorToMovers(scene: Scene, camera: Camera): void {
    const size = this.target.width;
    const now = moverFootprint(scene, camera, size);
    const redraw = now && this.moverMapCurrent ? now.clone().union(this.moverTexels) : null;
    this.moverTexels.copy(now ?? new Box2(new Vector2(0, 0), new Vector2(size, size)));
    if (!redraw) return;   // the whole map
    redraw.intersect(new Box2(new Vector2(0, 0), new Vector2(size, size)));
    if (redraw.isEmpty()) this.target.scissor.set(0, 0, 0, 0);   // nothing moved within the map
    else this.target.scissor.set(redraw.min.x, redraw.min.y, redraw.max.x - redraw.min.x, redraw.max.y - redraw.min.y);
    this.target.scissorTest = true;
  }

  dispose(): void {
    this.target.dispose();
    this.material.dispose();
  }
}
