// One triangle over the whole viewport: the screen-space passes (shadow resolve, composite, readback).
import { BufferAttribute, BufferGeometry, GLSL3, Mesh, OrthographicCamera, RawShaderMaterial, WebGLRenderTarget, WebGLRenderer } from "three";

export const FULLSCREEN_VERTEX = /* glsl */ `
precision highp float;
in vec3 position;
void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }`;

export class FullscreenPass {
  private readonly mesh: Mesh;
  private readonly camera = new OrthographicCamera();

  constructor() {
    const geometry = new BufferGeometry();
    geometry.setAttribute("position", new BufferAttribute(new Float32Array([-1, -1, 0, 3, -1, 0, -1, 3, 0]), 3));
    this.mesh = new Mesh(geometry);
    this.mesh.frustumCulled = false;
  }

  /** Run `material` once per pixel of `target` (null: the canvas). */
  render(renderer: WebGLRenderer, material: RawShaderMaterial, target: WebGLRenderTarget | null): void {
    this.mesh.material = material;
    renderer.setRenderTarget(target);
    renderer.render(this.mesh, this.camera);
  }

  dispose(): void {
    this.mesh.geometry.dispose();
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
