// The transform tool: a three.js TransformControls gizmo at the selected polygon's centre moves
// (W) or rotates (E) a pivot; the polygon's outline follows as a preview, and on release the
// pivot's motion is sent as one transform_component edit (the server moves the whole connected
// component and snaps again).
import * as THREE from "three";
import { TransformControls } from "three/examples/jsm/controls/TransformControls.js";
import type { Polygon } from "./api";
import type { Viewport } from "./scene";
import type { Store } from "./store";

export class TransformTool {
  private readonly gizmo: TransformControls;
  private readonly pivot = new THREE.Group();
  private polygon: number | null = null;
  private startMatrix = new THREE.Matrix4();

  constructor(private readonly viewport: Viewport, private readonly store: Store) {
    this.gizmo = new TransformControls(viewport.camera, viewport.renderer.domElement);
    this.gizmo.addEventListener("dragging-changed", (event) => {
      viewport.controls.enabled = !event.value; // the gizmo's drag is not an orbit
      if (!event.value) this.commit();
    });
    this.gizmo.addEventListener("change", () => viewport.requestRender());
    viewport.overlay.add(this.pivot);
  }

  start(polygon: Polygon): void {
    const corners = polygon.vertices3d.map((p) => this.viewport.toScene(p));
    const center = new THREE.Box3().setFromPoints(corners).getCenter(new THREE.Vector3());
    this.pivot.position.copy(center);
    this.pivot.quaternion.identity();
    this.pivot.updateMatrixWorld();
    this.startMatrix.copy(this.pivot.matrixWorld);
    const outline = new THREE.LineLoop(
      new THREE.BufferGeometry().setFromPoints(corners.map((p) => p.sub(center))),
      new THREE.LineBasicMaterial({ color: 0xff9d2e, depthTest: false }),
    );
    outline.renderOrder = 11;
    this.clearPreview();
    this.pivot.add(outline);
    this.polygon = polygon.id;
    this.gizmo.camera = this.viewport.camera;
    this.gizmo.attach(this.pivot);
    this.viewport.overlay.add(this.gizmo.getHelper());
    this.viewport.requestRender();
  }

  stop(): void {
    if (this.polygon === null) return;
    this.polygon = null;
    this.gizmo.detach();
    this.viewport.overlay.remove(this.gizmo.getHelper());
    this.clearPreview();
    this.viewport.requestRender();
  }

  key(key: string): boolean {
    if (key === "w") this.gizmo.setMode("translate");
    else if (key === "e") this.gizmo.setMode("rotate");
    else return false;
    return true;
  }

  /** The pivot's motion since the start, in world coordinates, as a row-major 4 x 4 matrix. */
  private commit(): void {
    if (this.polygon === null) return;
    this.pivot.updateMatrixWorld();
    const inScene = this.pivot.matrixWorld.clone().multiply(this.startMatrix.clone().invert());
    const origin = this.viewport.origin;
    const world = new THREE.Matrix4().makeTranslation(origin.x, origin.y, origin.z).multiply(inScene)
      .multiply(new THREE.Matrix4().makeTranslation(-origin.x, -origin.y, -origin.z));
    const e = world.elements; // column-major
    const matrix = [0, 1, 2, 3].map((row) => [0, 1, 2, 3].map((column) => e[4 * column + row]));
    const polygon = this.polygon;
    this.startMatrix.copy(this.pivot.matrixWorld); // further drags continue from here
    void this.store.apply({ op: "transform_component", polygon, matrix });
  }

  private clearPreview(): void {
    for (const child of [...this.pivot.children]) {
      this.pivot.remove(child);
      const line = child as THREE.LineLoop;
      line.geometry.dispose();
      (line.material as THREE.Material).dispose();
    }
  }
}
