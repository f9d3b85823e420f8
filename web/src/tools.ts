// The modal tools beyond selection: sketch a polygon on a plane by clicking its corners, and
// connect the selected polygon (the child) to the one clicked next (its parent).
import * as THREE from "three";
import type { Plane, Vec2 } from "./api";
import type { PointerHandler } from "./input";
import { planePoint, pointerOnPlane } from "./planemath";
import type { Viewport } from "./scene";
import type { Store } from "./store";

export type ToolName = "select" | "sketch" | "connect";

const SAME_CORNER = 1e-3; // m: the second click of a double-click repeats the last corner

export class Tools implements PointerHandler {
  tool: ToolName = "select";
  private plane: Plane | null = null;
  private corners: Vec2[] = [];
  private cursor: Vec2 | null = null;
  private preview: THREE.Line;
  private listeners: (() => void)[] = [];

  constructor(private readonly viewport: Viewport, private readonly store: Store) {
    this.preview = new THREE.Line(
      new THREE.BufferGeometry(),
      new THREE.LineBasicMaterial({ color: 0xff9d2e, depthTest: false }),
    );
    this.preview.renderOrder = 11;
    this.preview.frustumCulled = false;
    viewport.overlay.add(this.preview);
  }

  onChange(listener: () => void): void { this.listeners.push(listener); }

  use(tool: ToolName): void {
    this.corners = [];
    this.cursor = null;
    this.plane = null;
    if (tool === "sketch") {
      this.plane = this.sketchPlane();
      if (!this.plane) {
        this.store.status("select a plane or a polygon to sketch on", "error");
        tool = "select";
      } else {
        this.store.status("click the corners; double-click or Enter finishes, Escape cancels");
      }
    } else if (tool === "connect") {
      if (!this.store.selectedPolygon()) {
        this.store.status("select the child polygon first, then use connect and click its parent", "error");
        tool = "select";
      } else {
        this.store.status("click the parent polygon");
      }
    }
    this.tool = tool;
    this.drawPreview();
    this.listeners.forEach((listener) => listener());
  }

  click(event: PointerEvent, double: boolean): boolean {
    if (this.tool === "sketch" && this.plane) {
      const corner = pointerOnPlane(this.viewport, this.plane, event.clientX, event.clientY);
      const last = this.corners[this.corners.length - 1];
      if (corner && !(last && Math.hypot(corner[0] - last[0], corner[1] - last[1]) < SAME_CORNER)) this.corners.push(corner);
      // a double-click finishes, but only once there is a polygon to finish
      if (double && this.corners.length >= 3) void this.finishSketch();
      else this.drawPreview();
      return true;
    }
    if (this.tool === "connect") {
      const child = this.store.selectedPolygon()?.id;
      const parent = this.viewport.pick(event.clientX, event.clientY).find((id) => id !== child);
      this.use("select");
      if (child !== undefined && parent !== undefined) void this.store.apply({ op: "connect", child, parent });
      return true;
    }
    return false;
  }

  hover(event: PointerEvent): void {
    if (this.tool !== "sketch" || !this.plane) return;
    this.cursor = pointerOnPlane(this.viewport, this.plane, event.clientX, event.clientY);
    this.drawPreview();
  }

  async finishSketch(): Promise<void> {
    if (this.tool !== "sketch" || !this.plane) return;
    const plane = this.plane.id;
    const points = this.corners;
    this.use("select");
    if (points.length < 3) {
      this.store.status("a polygon needs at least three corners", "error");
      return;
    }
    await this.store.apply({ op: "sketch_polygon", plane, points });
  }

  private sketchPlane(): Plane | null {
    const selection = this.store.model?.selection;
    if (selection?.kind === "plane") return this.store.plane(selection.id) ?? null;
    const polygon = this.store.selectedPolygon();
    return polygon ? this.store.plane(polygon.plane) ?? null : null;
  }

  private drawPreview(): void {
    const plane = this.plane;
    const ring = plane ? [...this.corners, ...(this.cursor ? [this.cursor] : [])] : [];
    if (ring.length > 2) ring.push(ring[0]);
    const positions = plane ? ring.flatMap((uv) => this.viewport.toScene(planePoint(plane, uv)).toArray()) : [];
    this.preview.geometry.setAttribute("position", new THREE.Float32BufferAttribute(positions, 3));
    this.viewport.requestRender();
  }
}
