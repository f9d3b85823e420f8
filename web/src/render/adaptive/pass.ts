// Full-screen passes over a shared set of receiver uniforms, and float readback.
import { GLSL3, ShaderMaterial, type WebGLRenderer, type WebGLRenderTarget } from "three";
import { FullScreenQuad } from "three/examples/jsm/postprocessing/Pass.js";
import { FULLSCREEN_VERTEX } from "./glsl";

export class ScreenPass {
  readonly material: ShaderMaterial;
  private readonly quad: FullScreenQuad;

  /** `uniforms` may share value objects with other passes (the receiver uniforms). */
  constructor(uniforms: Record<string, { value: unknown }>, fragmentShader: string) {
    this.material = new ShaderMaterial({
      glslVersion: GLSL3, depthTest: false, depthWrite: false,
      uniforms, vertexShader: FULLSCREEN_VERTEX, fragmentShader,
    });
    this.quad = new FullScreenQuad(this.material);
  }

  get uniforms(): Record<string, { value: unknown }> {
    return this.material.uniforms;
  }

  /** Draw into `target` (its viewport decides where), or the canvas when null. Nothing is cleared:
   * a pass covers its viewport, and the counting passes fill an atlas tile by tile. */
  render(renderer: WebGLRenderer, target: WebGLRenderTarget | null): void {
    const autoClear = renderer.autoClear;
    renderer.autoClear = false;
    renderer.setRenderTarget(target);
    this.quad.render(renderer);
    renderer.autoClear = autoClear;
  }

  dispose(): void {
    this.quad.dispose();
    this.material.dispose();
  }
}

/** Read a rectangle of an RGBA float target; the call waits for the GPU (the frame's sync point). */
export function readFloats(renderer: WebGLRenderer, target: WebGLRenderTarget, x: number, y: number,
                           width: number, height: number): Float32Array {
  const out = new Float32Array(4 * width * height);
  renderer.readRenderTargetPixels(target, x, y, width, height, out);
  return out;
}
