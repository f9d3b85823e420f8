// The screen-space inputs of the shadow passes, rendered once per frame: world position with the linear
// view depth (w = 0: no surface) and the world normal. Both the PCSS baseline and the temporal renderer
// shade from it, so neither pays for overdraw and both read the same surfaces.
import { Camera, DoubleSide, FloatType, GLSL3, NearestFilter, RawShaderMaterial, Scene, WebGLRenderTarget, WebGLRenderer } from "three";
import { MOVING_LAYER, clearAttachments, renderWithMaterial } from "../pcss";

const VERTEX = /* glsl */ `
precision highp float;
uniform mat4 modelMatrix;
uniform mat4 viewMatrix;
uniform mat4 projectionMatrix;
in vec3 position;
in vec3 normal;
out vec3 vWorld;
out vec3 vNormal;
out float vDepth;
void main() {
  vec4 world = modelMatrix * vec4(position, 1.0);
  vec4 view = viewMatrix * world;
  vWorld = world.xyz;
  vNormal = transpose(inverse(mat3(modelMatrix))) * normal;
  vDepth = -view.z;
  gl_Position = projectionMatrix * view;
}`;

const FRAGMENT = /* glsl */ `
precision highp float;
in vec3 vWorld;
in vec3 vNormal;
in float vDepth;
layout(location = 0) out vec4 position;
layout(location = 1) out vec4 normal;
void main() {
  position = vec4(vWorld, vDepth);
  normal = vec4(normalize(gl_FrontFacing ? vNormal : -vNormal), 1.0);
}`;

export class GBuffer {
  readonly target: WebGLRenderTarget;
  private readonly material = new RawShaderMaterial({
    glslVersion: GLSL3, vertexShader: VERTEX, fragmentShader: FRAGMENT, side: DoubleSide,
  });

  constructor(width: number, height: number) {
    this.target = new WebGLRenderTarget(width, height, {
      count: 2, type: FloatType, minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: true,
    });
  }

  get position() { return this.target.textures[0]; }
  get normal() { return this.target.textures[1]; }

  /** Render every object `camera` sees, moving ones included (the camera's layers are restored). */
  render(renderer: WebGLRenderer, scene: Scene, camera: Camera): void {
    const mask = camera.layers.mask;
    camera.layers.enable(MOVING_LAYER);
    renderer.setRenderTarget(this.target);
    clearAttachments(renderer, [0, 0]);
    renderWithMaterial(renderer, scene, camera, this.material);
    camera.layers.mask = mask;
  }

  setSize(width: number, height: number): void { this.target.setSize(width, height); }

  dispose(): void {
    this.target.dispose();
    this.material.dispose();
  }
}
