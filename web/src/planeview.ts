// Plane view: an orthographic camera looking straight at the selected polygon's plane, with
// everything in front of the plane cut away. The selected polygon's vertices, edges and inside
// can be dragged there, and right-click removes or adds vertices.
import * as THREE from "three";
import type { Plane, Polygon, Vec2, Vec3 } from "./api";
import { Grab, grabAt } from "./grab";
import type { PointerHandler } from "./input";
import { insideRing, planeCoordinates, planePoint, pointerOnPlane } from "./planemath";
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
  private restoreView: (() => void) | null = null;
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
    const plane = this.store.activePlane();
    if (!plane) {
      this.store.status("select a polygon, a plane or a segment first: plane view looks at its plane", "error");
      return;
    }
    const { center, span } = this.framing(plane);
    this.restoreView ??= this.viewport.saveView();
    this.plane = plane;
    // the near plane just in front of the plane cuts away what stands before it
    this.viewport.viewAlong(center, new THREE.Vector3(...plane.normal), new THREE.Vector3(...plane.v), span * 0.8 + 0.5,
      SECTION_MARGIN);
    this.refreshHandles();
    this.listeners.forEach((listener) => listener());
  }

  /** Where plane view centres on `plane` and how much of it it shows: the selected polygon, else
   * the plane's polygons, else its segment's points, else its origin. */
  private framing(plane: Plane): { center: THREE.Vector3; span: number } {
    const selected = this.store.selectedPolygon();
    const polygons = selected?.plane === plane.id ? [selected]
      : this.store.model!.polygons.filter((polygon) => polygon.plane === plane.id);
    if (polygons.length) {
      const corners = polygons.flatMap((polygon) => polygon.vertices3d.map((p) => this.viewport.toScene(p)));
      const box = new THREE.Box3().setFromPoints(corners);
      return { center: box.getCenter(new THREE.Vector3()), span: box.getSize(new THREE.Vector3()).length() / Math.SQRT2 };
    }
    const points = this.viewport.cloud.centroidOf(plane.segment);
    const onPlane = (point: THREE.Vector3) => {
      const normal = new THREE.Vector3(...plane.normal);
      const scene = this.viewport.toScene(plane.origin);
      return point.clone().addScaledVector(normal, scene.clone().sub(point).dot(normal));
    };
    return { center: onPlane(points ?? this.viewport.toScene(plane.origin)), span: 5 };
  }

  exit(): void {
    if (!this.active) return;
    this.plane = null;
    this.drag = null;
    this.restoreView?.();
    this.restoreView = null;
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
      void this.dropPolygon(polygon, by);
    }
  }

  /** A polygon dragged by `by`: moved there, and merged with the coplanar polygon it was dropped
   * on (its centre inside that one), if any. */
  private async dropPolygon(polygon: number, by: Vec2): Promise<void> {
    const dragged = this.store.polygon(polygon)!;
    const center: Vec2 = [0, 1].map((axis) =>
      dragged.outer.reduce((sum, p) => sum + p[axis], 0) / dragged.outer.length + by[axis]) as Vec2;
    const target = this.polygonUnder(planePoint(this.plane!, center), polygon);
    const moved = await this.store.apply({ op: "move_polygon", polygon, by });
    if (moved && target !== undefined) await this.store.apply({ op: "merge", polygons: [target, polygon] });
  }

  /** Another polygon (no side face) on a plane within 5 degrees of the viewed one and within 1% of
   * the view's height of `point`, with `point` inside it. */
  private polygonUnder(point: Vec3, except: number): number | undefined {
    const viewed = this.plane!;
    const tolerance = 0.01 * (this.viewport.orthographic.top - this.viewport.orthographic.bottom);
    return this.store.model!.polygons.find((other) => {
      if (other.id === except || other.side_of !== null) return false;
      const plane = this.store.plane(other.plane)!;
      const cosine = plane.normal.reduce((sum, x, i) => sum + x * viewed.normal[i], 0);
      const distance = Math.abs(plane.normal.reduce((sum, x, i) => sum + x * point[i], 0) - plane.offset);
      return cosine > Math.cos((5 * Math.PI) / 180) && distance < tolerance &&
        insideRing(planeCoordinates(plane, point), other.outer);
    })?.id;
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
