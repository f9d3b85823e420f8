// Shadow maps of the light's sampling points: perspective cameras at points of the light's plane,
// all with the light's orientation and one shared window, writing linear 32-bit depth (distance
// from the light's plane) into the layers of one R32F texture array (thesis §3.4.1: 32-bit float,
// linear depth). The maps, the shaders that read them and the CPU agree through `window`.
import {
  Box3, DoubleSide, FloatType, Matrix4, NearestFilter, PerspectiveCamera, RedFormat, ShaderMaterial,
  Vector3, Vector4, WebGLArrayRenderTarget, GLSL3,
  type Object3D, type Scene, type Vector2, type WebGLRenderer,
} from "three";
import type { AreaLight } from "./light";

const DEPTH_MATERIAL = new ShaderMaterial({
  glslVersion: GLSL3,
  side: DoubleSide,
  vertexShader: /* glsl */ `
    out float vDepth;
    void main() {
      vec4 view = modelViewMatrix * vec4(position, 1.0);
      vDepth = -view.z;
      gl_Position = projectionMatrix * view;
    }`,
  fragmentShader: /* glsl */ `
    precision highp float;
    in float vDepth;
    layout(location = 0) out vec4 depth;
    void main() { depth = vec4(vDepth, 0.0, 0.0, 1.0); }`,
});

export class ShadowMapArray {
  readonly target: WebGLArrayRenderTarget;
  /** The maps' shared window on the plane at depth 1 of the light frame: x0, y0, x1, y1. */
  readonly window = new Vector4();
  readonly worldToLight = new Matrix4();
  /** The maps' depth range (from the light's plane), set by `fit`. */
  near = 0.1;
  far = 100;
  private readonly camera = new PerspectiveCamera();

  constructor(readonly size: number, readonly capacity: number) {
    this.target = new WebGLArrayRenderTarget(size, size, capacity, {
      type: FloatType, format: RedFormat, minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: true,
    });
    this.camera.matrixAutoUpdate = false;
  }

  /** Fit the window and depth range so that every sampling point sees all of `bounds`. */
  fit(light: AreaLight, bounds: Box3): void {
    light.worldToLight(this.worldToLight);
    const x: number[] = [], y: number[] = [];
    let near = Infinity, far = 0;
    for (const corner of boxCorners(bounds)) {
      const p = corner.applyMatrix4(this.worldToLight);
      const depth = -p.z;
      if (depth <= 0) throw new Error("the shadow bounds reach behind the area light: move the light out of them");
      near = Math.min(near, depth);
      far = Math.max(far, depth);
      // the line from a light corner through p, on the plane at depth 1 (extremes lie at light corners)
      for (const sx of [-light.width / 2, light.width / 2]) x.push(sx + (p.x - sx) / depth);
      for (const sy of [-light.height / 2, light.height / 2]) y.push(sy + (p.y - sy) / depth);
    }
    this.window.set(Math.min(...x), Math.min(...y), Math.max(...x), Math.max(...y));
    this.near = near * 0.5;
    this.far = far * 1.5;
  }

  /** Render the maps of the sampling points `offsets` (light plane) into `layers`. */
  render(renderer: WebGLRenderer, scene: Scene, offsets: Vector2[], layers: number[],
         casts: (object: Object3D) => boolean): void {
    const restore = hideAllBut(scene, casts);
    const override = scene.overrideMaterial;
    scene.overrideMaterial = DEPTH_MATERIAL;
    const lightToWorld = this.worldToLight.clone().invert();
    const { x: x0, y: y0, z: x1, w: y1 } = this.window;
    const n = this.near;
    offsets.forEach((s, k) => {
      // off-axis frustum from s through the shared window, scaled onto the near plane
      this.camera.projectionMatrix.makePerspective((x0 - s.x) * n, (x1 - s.x) * n, (y1 - s.y) * n, (y0 - s.y) * n, n, this.far);
      this.camera.projectionMatrixInverse.copy(this.camera.projectionMatrix).invert();
      this.camera.matrixWorld.copy(lightToWorld).multiply(new Matrix4().makeTranslation(s.x, s.y, 0));
      this.camera.matrixWorldInverse.copy(this.camera.matrixWorld).invert();
      renderer.setRenderTarget(this.target, layers[k]);
      renderer.setClearColor(0x000000, 0);
      renderer.clear(true, true, false);
      renderer.render(scene, this.camera);
    });
    scene.overrideMaterial = override;
    restore();
  }

  dispose(): void {
    this.target.dispose();
  }
}

function boxCorners(box: Box3): Vector3[] {
  const corners: Vector3[] = [];
  for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y]) for (const z of [box.min.z, box.max.z]) {
    corners.push(new Vector3(x, y, z));
  }
  return corners;
}

/** Hide every visible leaf that `keep` rejects (lines, points, helpers); returns the undo. */
export function hideAllBut(scene: Scene, keep: (object: Object3D) => boolean): () => void {
  const hidden: Object3D[] = [];
  scene.traverseVisible((object) => {
    if ((object as { isMesh?: boolean }).isMesh || (object as { isLine?: boolean }).isLine || (object as { isPoints?: boolean }).isPoints) {
      if (!keep(object)) hidden.push(object);
    }
  });
  hidden.forEach((object) => (object.visible = false));
  return () => hidden.forEach((object) => (object.visible = true));
}
