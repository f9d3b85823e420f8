// The camera's view as the screen-space shadow passes need it, in one MRT draw per frame: world position
// with the linear view depth in w (0: no surface) and the world normal turned towards the camera, both
// in float at the view's resolution. Shared by the adaptive renderer (arealight.ts), the PCSS baseline and
// the temporal renderer, so they all shade the same surfaces and none pays for overdraw.
import {
  DoubleSide, FloatType, GLSL3, NearestFilter, ShaderMaterial, WebGLRenderTarget,
  type Camera, type Scene, type Texture, type WebGLRenderer,
} from "three";
import { MOVING_LAYER, clearAttachments, renderWithMaterial } from "../pcss";

const VERTEX = /* glsl */ `
out vec3 vWorld;
out float vDepth;
void main() {
  vec4 world = modelMatrix * vec4(position, 1.0);
  vec4 view = viewMatrix * world;
  vWorld = world.xyz;
  vDepth = -view.z;
  gl_Position = projectionMatrix * view;
}`;

// the face normal from derivatives: exact for flat faces (building models, boxes), needs no attribute
const FRAGMENT = /* glsl */ `
precision highp float;
in vec3 vWorld;
in float vDepth;
layout(location = 0) out vec4 gPosition;
layout(location = 1) out vec4 gNormal;
void main() {
  vec3 n = normalize(cross(dFdx(vWorld), dFdy(vWorld)));
  if (dot(n, cameraPosition - vWorld) < 0.0) n = -n;
  gPosition = vec4(vWorld, vDepth);
  gNormal = vec4(n, 0.0);
}`;

export class GBuffer {
  readonly target: WebGLRenderTarget;
  private readonly material = new ShaderMaterial({
    glslVersion: GLSL3, vertexShader: VERTEX, fragmentShader: FRAGMENT, side: DoubleSide,
  });

  constructor(width: number, height: number) {
    this.target = new WebGLRenderTarget(width, height, {
      count: 2, type: FloatType, minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: true,
    });
  }

  get position(): Texture { return this.target.textures[0]; }
  get normal(): Texture { return this.target.textures[1]; }
  get width(): number { return this.target.width; }
  get height(): number { return this.target.height; }

  /**
   * Render every visible object `camera` sees, the moving ones (MOVING_LAYER) included; the camera's
   * layers are restored. Callers that want only some receivers hide the others around the call.
   */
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
