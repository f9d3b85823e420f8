// The modal tools beyond selection:
// - sketch: a polygon on the active plane from clicked corners;
// - connect: the selected polygon (the child) to the one clicked next (its parent);
// - hinge: a new plane through an edge of the selected polygon: click the edge, the view turns to
//   look along it, click one point the plane passes through;
// - flip: the selected polygon onto the plane of the polygon or segment clicked next;
// - transform: move or rotate the selected polygon's connected component with a gizmo (transform.ts).
import * as THREE from "three";
import type { Plane, Vec2 } from "./api";
import { grabAt } from "./grab";
import type { PointerHandler } from "./input";
import { planePoint, pointerOnPlane } from "./planemath";
import type { Viewport } from "./scene";
import type { Store } from "./store";
import { TransformTool } from "./transform";

export type ToolName = "select" | "sketch" | "connect" | "hinge" | "flip" | "transform";

const SAME_CORNER = 1e-3; // m: the second click of a double-click repeats the last corner

/** What a tool needs selected, and what the status bar says when it starts. */
const NEEDS_POLYGON: Partial<Record<ToolName, [string, string]>> = {
  connect: ["select the child polygon first, then use connect and click its parent", "click the parent polygon"],
  hinge: ["select a polygon first: the new plane hinges on one of its edges", "click the edge the new plane hinges on"],
  flip: ["select the polygon to flip first", "click the polygon or cloud segment whose plane it goes onto"],
  transform: ["select a polygon first: its connected component is transformed",
    "drag the gizmo: W move, E rotate; Escape ends"],
};

export class Tools implements PointerHandler {
  tool: ToolName = "select";
  private plane: Plane | null = null;
  private corners: Vec2[] = [];
  private cursor: Vec2 | null = null;
  private hinge: { polygon: number; ring: number; edge: number; restoreView: () => void } | null = null;
  private preview: THREE.Line;
  private transform: TransformTool;
  private listeners: (() => void)[] = [];

  constructor(private readonly viewport: Viewport, private readonly store: Store) {
    this.preview = new THREE.Line(
      new THREE.BufferGeometry(),
      new THREE.LineBasicMaterial({ color: 0xff9d2e, depthTest: false }),
    );
    this.preview.renderOrder = 11;
    this.preview.frustumCulled = false;
    viewport.overlay.add(this.preview);
    this.transform = new TransformTool(viewport, store);
  }

  onChange(listener: () => void): void { this.listeners.push(listener); }

  use(tool: ToolName): void {
    this.corners = [];
    this.cursor = null;
    this.plane = null;
    this.hinge?.restoreView();
    this.hinge = null;
    this.transform.stop();
    const polygon = this.store.selectedPolygon();
    const needs = NEEDS_POLYGON[tool];
    if (tool === "sketch") {
      this.plane = this.store.activePlane() ?? null;
      if (!this.plane) {
        this.store.status("select a plane, a polygon or a cloud segment to sketch on", "error");
        tool = "select";
      } else {
        this.store.status("click the corners; double-click or Enter finishes, Escape cancels");
      }
    } else if (needs) {
      if (!polygon) {
        this.store.status(needs[0], "error");
        tool = "select";
      } else {
        this.store.status(needs[1]);
        if (tool === "transform") this.transform.start(polygon);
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
    const selected = this.store.selectedPolygon()?.id;
    if (this.tool === "connect") {
      const parent = this.viewport.pick(event.clientX, event.clientY).find((id) => id !== selected);
      this.use("select");
      if (selected !== undefined && parent !== undefined) void this.store.apply({ op: "connect", child: selected, parent });
      return true;
    }
    if (this.tool === "flip") {
      const target = this.viewport.pick(event.clientX, event.clientY).find((id) => id !== selected);
      const segment = target === undefined ? this.viewport.pickSegment(event.clientX, event.clientY) : undefined;
      const plane = target !== undefined ? this.store.polygon(target)?.plane
        : segment !== undefined ? this.store.segmentPlane(segment)?.id : undefined;
      this.use("select");
      if (selected !== undefined && plane !== undefined) void this.store.apply({ op: "flip_polygon", polygon: selected, plane });
      else this.store.status("nothing there to flip onto", "error");
      return true;
    }
    if (this.tool === "hinge") {
      if (this.hinge) this.finishHinge(event);
      else this.startHinge(event);
      return true;
    }
    return this.tool === "transform"; // clicks beside the gizmo keep the selection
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

  /** Keys the active tool answers (transform: W/E for move/rotate). */
  key(key: string): boolean {
    return this.tool === "transform" && this.transform.key(key);
  }

  /** First hinge click: the edge under the pointer; then look along it, the polygon edge-on. */
  private startHinge(event: PointerEvent): void {
    const polygon = this.store.selectedPolygon();
    const grab = polygon && grabAt(polygon, (p) => this.viewport.screenOf(p), event.clientX, event.clientY);
    if (!polygon || grab?.kind !== "edge") {
      this.store.status("click on an edge of the selected polygon", "error");
      return;
    }
    const ring = [polygon.vertices3d, ...polygon.holes3d][grab.ring];
    const [a, b] = [ring[grab.edge], ring[(grab.edge + 1) % ring.length]].map((p) => this.viewport.toScene(p));
    const normal = new THREE.Vector3(...this.store.plane(polygon.plane)!.normal);
    const span = new THREE.Box3().setFromObject(this.viewport.polygons.group).getSize(new THREE.Vector3()).length();
    const restoreView = this.viewport.saveView();
    this.viewport.viewAlong(a.clone().add(b).multiplyScalar(0.5), a.clone().sub(b), normal, span / 3);
    this.hinge = { polygon: polygon.id, ring: grab.ring, edge: grab.edge, restoreView };
    this.store.status("click a point the new plane passes through (the edge is seen end-on); Escape cancels");
  }

  /** Second hinge click: the point where the pointer's ray (along the edge) crosses the plane
   * across the edge through its middle. */
  private finishHinge(event: PointerEvent): void {
    const hinge = this.hinge!;
    const polygon = this.store.polygon(hinge.polygon)!;
    const ring = [polygon.vertices3d, ...polygon.holes3d][hinge.ring];
    const [a, b] = [ring[hinge.edge], ring[(hinge.edge + 1) % ring.length]].map((p) => this.viewport.toScene(p));
    const across = new THREE.Plane().setFromNormalAndCoplanarPoint(b.clone().sub(a).normalize(), a.clone().add(b).multiplyScalar(0.5));
    const hit = this.viewport.rayAt(event.clientX, event.clientY).ray.intersectPlane(across, new THREE.Vector3());
    this.use("select");
    if (!hit) return;
    const point = hit.add(this.viewport.origin).toArray();
    void this.store.apply({ op: "sketch_plane", polygon: hinge.polygon, ring: hinge.ring, edge: hinge.edge, point });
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
