// Plane view: an orthographic camera looking straight at the selected polygon's plane, with
// everything in front of the plane cut away. The selected polygon's vertices, edges and inside
// can be dragged there, and right-click removes or adds vertices.
import * as THREE from "three";
import type { Plane, Polygon, Vec2 } from "./api";
import { Grab, grabAt } from "./grab";
import type { PointerHandler } from "./input";
import { planePoint, pointerOnPlane } from "./planemath";
import type { Viewport } from "./scene";
import type { Store } from "./store";

const MIN_DRAG = 1e-4;       // m: shorter drags are clicks and change nothing
const SECTION_MARGIN = 0.02; // m in front of the plane that stays visible

interface Drag {
  polygon: number;
  grab: Grab | { kind: "polygon" };
  from: Vec2;
  to: Vec2;
}

export class PlaneView implements PointerHandler {
  plane: Plane | null = null;
  private handles: THREE.Points;
  private drag: Drag | null = null;
  private savedCamera: { position: THREE.Vector3; target: THREE.Vector3 } | null = null;
  private listeners: (() => void)[] = [];

  constructor(private readonly viewport: Viewport, private readonly store: Store, private readonly enabled: () => boolean) {
    this.handles = new THREE.Points(
      new THREE.BufferGeometry(),
      new THREE.PointsMaterial({ color: 0xffffff, size: 9, sizeAttenuation: false, depthTest: false }),
    );
    this.handles.renderOrder = 10;
    this.handles.frustumCulled = false;
    viewport.overlay.add(this.handles);
    store.onModel(() => this.refreshHandles());
    viewport.container.addEventListener("contextmenu", (event) => this.contextMenu(event));
  }

  get active(): boolean { return this.plane !== null; }

  onChange(listener: () => void): void { this.listeners.push(listener); }

  toggle(): void {
    if (this.active) this.exit();
    else this.enter();
  }

  enter(): void {
    const polygon = this.store.selectedPolygon();
    const plane = polygon && this.store.plane(polygon.plane);
    if (!polygon || !plane) {
      this.store.status("select a polygon first: plane view looks at its plane", "error");
      return;
    }
    const { viewport } = this;
    if (!this.savedCamera) {
      this.savedCamera = { position: viewport.perspective.position.clone(), target: viewport.controls.target.clone() };
    }
    this.plane = plane;
    const center = viewport.toScene(centroid(polygon));
    const normal = new THREE.Vector3(...plane.normal);
    const depth = new THREE.Box3().setFromObject(viewport.polygons.group).getSize(new THREE.Vector3()).length() + 10;
    const camera = viewport.orthographic;
    camera.position.copy(center).addScaledVector(normal, depth);
    camera.up.set(...plane.v);
    camera.near = depth - SECTION_MARGIN;
    camera.far = depth * 3;
    camera.zoom = 1;
    const span = spanOf(polygon) * 0.8 + 0.5;
    camera.top = span;
    camera.bottom = -span;
    viewport.controls.enableRotate = false;
    viewport.controls.touches.ONE = THREE.TOUCH.PAN;
    viewport.useCamera(camera, center);
    this.refreshHandles();
    this.listeners.forEach((listener) => listener());
  }

  exit(): void {
    if (!this.active) return;
    const { viewport } = this;
    this.plane = null;
    this.drag = null;
    viewport.controls.enableRotate = true;
    viewport.controls.touches.ONE = THREE.TOUCH.ROTATE;
    if (this.savedCamera) {
      viewport.perspective.position.copy(this.savedCamera.position);
      viewport.useCamera(viewport.perspective, this.savedCamera.target);
      this.savedCamera = null;
    }
    this.refreshHandles();
    this.listeners.forEach((listener) => listener());
  }

  /** Left-drag: a vertex (move_vertex), an edge (move_edge) or the inside (move_polygon). */
  down(event: PointerEvent): boolean {
    const polygon = this.editable();
    if (!polygon || !this.plane || !this.enabled()) return false;
    const from = pointerOnPlane(this.viewport, this.plane, event.clientX, event.clientY);
    if (!from) return false;
    const grab = grabAt(polygon, (p) => this.viewport.screenOf(p), event.clientX, event.clientY);
    const inside = this.viewport.pick(event.clientX, event.clientY).includes(polygon.id);
    if (!grab && !inside) return false;
    this.drag = { polygon: polygon.id, grab: grab ?? { kind: "polygon" }, from, to: from };
    return true;
  }

  move(event: PointerEvent): void {
    if (!this.drag || !this.plane) return;
    this.drag.to = pointerOnPlane(this.viewport, this.plane, event.clientX, event.clientY) ?? this.drag.to;
    this.refreshHandles();
  }

  up(event: PointerEvent): void {
    this.move(event);
    const drag = this.drag;
    this.drag = null;
    const by: Vec2 = drag ? [drag.to[0] - drag.from[0], drag.to[1] - drag.from[1]] : [0, 0];
    if (!drag || Math.hypot(...by) < MIN_DRAG) {
      this.refreshHandles();
      return;
    }
    const { grab, polygon } = drag;
    if (grab.kind === "vertex") {
      const target = this.store.polygon(polygon)!;
      const start = (grab.ring === 0 ? target.outer : target.holes[grab.ring - 1])[grab.vertex];
      void this.store.apply({ op: "move_vertex", polygon, ring: grab.ring, vertex: grab.vertex, to: [start[0] + by[0], start[1] + by[1]] });
    } else if (grab.kind === "edge") {
      void this.store.apply({ op: "move_edge", polygon, ring: grab.ring, edge: grab.edge, by });
    } else {
      void this.store.apply({ op: "move_polygon", polygon, by });
    }
  }

  /** Right-click: remove the vertex under the pointer, or add one where the pointer is on an edge. */
  private contextMenu(event: MouseEvent): void {
    const polygon = this.editable();
    if (!polygon || !this.plane || !this.enabled()) return;
    event.preventDefault();
    const grab = grabAt(polygon, (p) => this.viewport.screenOf(p), event.clientX, event.clientY);
    if (grab?.kind === "vertex") {
      void this.store.apply({ op: "remove_vertex", polygon: polygon.id, ring: grab.ring, vertex: grab.vertex });
    } else if (grab?.kind === "edge") {
      const at = pointerOnPlane(this.viewport, this.plane, event.clientX, event.clientY);
      void this.store.apply({ op: "add_vertex", polygon: polygon.id, ring: grab.ring, edge: grab.edge, ...(at ? { at } : {}) });
    }
  }

  /** The selected polygon when it lies on the viewed plane (only then are its vertices handles). */
  private editable(): Polygon | undefined {
    const polygon = this.store.selectedPolygon();
    return this.plane && polygon?.plane === this.plane.id ? polygon : undefined;
  }

  /** Handles at the vertices, shifted as the current drag would move them. */
  private refreshHandles(): void {
    const polygon = this.editable();
    const plane = this.plane;
    const positions: number[] = [];
    if (polygon && plane) {
      const drag = this.drag;
      const by: Vec2 = drag ? [drag.to[0] - drag.from[0], drag.to[1] - drag.from[1]] : [0, 0];
      [polygon.outer, ...polygon.holes].forEach((ring, ringIndex) =>
        ring.forEach(([u, v], vertex) => {
          const moves = drag && movesVertex(drag.grab, ringIndex, vertex, ring.length);
          const uv: Vec2 = moves ? [u + by[0], v + by[1]] : [u, v];
          positions.push(...this.viewport.toScene(planePoint(plane, uv)).toArray());
        }),
      );
    }
    this.handles.geometry.setAttribute("position", new THREE.Float32BufferAttribute(positions, 3));
    this.viewport.requestRender();
  }
}

function movesVertex(grab: Drag["grab"], ring: number, vertex: number, ringLength: number): boolean {
  if (grab.kind === "polygon") return true;
  if (grab.ring !== ring) return false;
  if (grab.kind === "vertex") return grab.vertex === vertex;
  return vertex === grab.edge || vertex === (grab.edge + 1) % ringLength;
}

function centroid(polygon: Polygon): [number, number, number] {
  const sum = [0, 0, 0];
  for (const point of polygon.vertices3d) point.forEach((value, axis) => (sum[axis] += value));
  return sum.map((value) => value / polygon.vertices3d.length) as [number, number, number];
}

function spanOf(polygon: Polygon): number {
  const us = polygon.outer.map((p) => p[0]);
  const vs = polygon.outer.map((p) => p[1]);
  return Math.max(Math.max(...us) - Math.min(...us), Math.max(...vs) - Math.min(...vs));
}
