// A rectangular area light: a centre, an orientation and a size. It emits from its local −Z side,
// the way a three.js camera looks, so a sample point's shadow-map camera is the light's own frame
// shifted within the light's plane (thesis §3.3.3: perspective shadow maps from sampling points).
import { Matrix4, Quaternion, Vector2, Vector3 } from "three";

const Z_UP = new Vector3(0, 0, 1);
const Y_UP = new Vector3(0, 1, 0);

export class AreaLight {
  readonly position = new Vector3();
  readonly quaternion = new Quaternion();

  constructor(public width = 1, public height = 1) {}

  /** Turn the emitting side towards `target`; the width axis stays perpendicular to `up`. */
  lookAt(target: Vector3, up: Vector3 = Z_UP): this {
    const direction = new Vector3().subVectors(this.position, target).normalize();
    const safeUp = Math.abs(direction.dot(up)) > 0.999 ? (up === Y_UP ? Z_UP : Y_UP) : up;
    this.quaternion.setFromRotationMatrix(new Matrix4().lookAt(this.position, target, safeUp));
    return this;
  }

  /** World → light frame (x along the width, y along the height, the scene at negative z). */
  worldToLight(out = new Matrix4()): Matrix4 {
    return out.compose(this.position, this.quaternion, new Vector3(1, 1, 1)).invert();
  }

  /** The offset in the light's plane of the point at (u, v) ∈ [0, 1]² of the rectangle. */
  offset(u: number, v: number, out = new Vector2()): Vector2 {
    return out.set((u - 0.5) * this.width, (v - 0.5) * this.height);
  }

  /** The world position of the point at (u, v) ∈ [0, 1]². */
  worldPoint(u: number, v: number, out = new Vector3()): Vector3 {
    const o = this.offset(u, v);
    return out.set(o.x, o.y, 0).applyQuaternion(this.quaternion).add(this.position);
  }
}
