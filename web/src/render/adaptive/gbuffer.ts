// The camera's view as the shadow passes need it: world position (w = 1 where a surface was drawn)
// and a normal turned towards the camera, at full resolution, in float (one MRT draw per frame).
// The comparison passes read it at their own, possibly lower, resolution.
import {
  DoubleSide, FloatType, GLSL3, NearestFilter, ShaderMaterial, WebGLRenderTarget,
  type Camera, type Object3D, type Scene, type Texture, type WebGLRenderer,
} from "three";
import { hideAllBut } from "./shadowmaps";

const GBUFFER_MATERIAL = new ShaderMaterial({
  glslVersion: GLSL3,
  side: DoubleSide,
  vertexShader: /* glsl */ `
    out vec3 vWorld;
    void main() {
      vec4 world = modelMatrix * vec4(position, 1.0);
      vWorld = world.xyz;
      gl_Position = projectionMatrix * viewMatrix * world;
    }`,
  // the face normal from derivatives: exact for the flat faces of building models, needs no attribute
  fragmentShader: /* glsl */ `
    precision highp float;
    in vec3 vWorld;
    layout(location = 0) out vec4 gPosition;
    layout(location = 1) out vec4 gNormal;
    void main() {
      vec3 n = normalize(cross(dFdx(vWorld), dFdy(vWorld)));
      if (dot(n, cameraPosition - vWorld) < 0.0) n = -n;
      gPosition = vec4(vWorld, 1.0);
      gNormal = vec4(n, 0.0);
    }`,
});

export class GBuffer {
  readonly target: WebGLRenderTarget;

  constructor(width: number, height: number) {
    this.target = new WebGLRenderTarget(width, height, {
      count: 2, type: FloatType, minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: true,
    });
  }

  get position(): Texture { return this.target.textures[0]; }
  get normal(): Texture { return this.target.textures[1]; }
  get width(): number { return this.target.width; }
  get height(): number { return this.target.height; }

  setSize(width: number, height: number): void {
    this.target.setSize(width, height);
  }

  render(renderer: WebGLRenderer, scene: Scene, camera: Camera, receives: (object: Object3D) => boolean): void {
    const restore = hideAllBut(scene, receives);
    const override = scene.overrideMaterial;
    const background = scene.background;
    scene.overrideMaterial = GBUFFER_MATERIAL;
    scene.background = null;
    renderer.setRenderTarget(this.target);
    renderer.setClearColor(0x000000, 0);
    renderer.clear(true, true, false);
    renderer.render(scene, camera);
    scene.overrideMaterial = override;
    scene.background = background;
    restore();
  }

  dispose(): void {
    this.target.dispose();
  }
}
