// The shadow pass of the temporal renderer (thesis 4.3.2, Fig. 4.5): the PCSS linear-depth map and, beside
// it as a second render target, the 8-bit movement map. Moving objects are drawn first into both; then the
// movement map is released as a draw buffer and the static objects follow, so a static object in front
// of a moving one (seen from the light) cannot hide it from the map (Fig. 4.6). The map's mipmaps let one
// bilinear lookup, refined by a few texel fetches where it finds movement, answer "is anything moving
// within the blocker-search radius?" (Eq. 4.3, Fig. 4.7).
// When nothing is on the moving layer, or the light moved (every value is recomputed anyway), the map is
// not needed: PCSS's own depth pass runs instead, and no mipmaps are built. With nothing moving and the
// light where it was, even that map is last frame's: static objects do not move (the premise of the whole
// renderer, MOVING_LAYER), so it is kept instead of being drawn again.
import {
  GLSL3, LinearFilter, LinearMipmapNearestFilter, Object3D, RawShaderMaterial, RedFormat, Scene, Texture,
  UnsignedByteType, WebGLRenderTarget, WebGLRenderer, DoubleSide,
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

export class MovementShadowPass {
  readonly target: WebGLRenderTarget;
  /** PCSS's own map holds the static scene from the current light pose */
  private staticMapCurrent = false;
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
      return false;
    }
    this.staticMapCurrent = false;
    pcss.update();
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
    pcss.uniforms.pcssDepthMap.value = this.depthMap;
    return true;
  }

  dispose(): void {
    this.target.dispose();
    this.material.dispose();
  }
}
