// Screen-space passes (PCSS, the temporal resolve, composite, readback): three's FullScreenQuad (one
// triangle over the viewport) drawn with a raw GLSL3 material. Nothing is cleared first: every pass
// writes each pixel of its target.
import { GLSL3, RawShaderMaterial, WebGLRenderTarget, WebGLRenderer } from "three";
import { FullScreenQuad } from "three/examples/jsm/postprocessing/Pass.js";

export const FULLSCREEN_VERTEX = /* glsl */ `
precision highp float;
in vec3 position;
void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }`;

export class FullscreenPass {
  private readonly quad = new FullScreenQuad();

  /** Run `material` once per pixel of `target` (null: the canvas). */
  render(renderer: WebGLRenderer, material: RawShaderMaterial, target: WebGLRenderTarget | null): void {
    const { autoClear } = renderer;
    this.quad.material = material;
    renderer.setRenderTarget(target);
    renderer.autoClear = false;
    this.quad.render(renderer);
    renderer.autoClear = autoClear;
  }

  dispose(): void {
    this.quad.dispose();
  }
}

/** A screen-space material: no depth test or write, the full-screen vertex shader. */
export function screenMaterial(fragmentShader: string, uniforms: Record<string, { value: unknown }>,
  defines: Record<string, string | number> = {}): RawShaderMaterial {
  return new RawShaderMaterial({
    glslVersion: GLSL3, vertexShader: FULLSCREEN_VERTEX, fragmentShader, uniforms, defines,
    depthTest: false, depthWrite: false,
  });
}
