// Model refinement in the shot view (thesis 6.6.1): the selected polygon, wherever it was modelled,
// is reprojected into the shot shown and its outline's vertices can be dragged there. The pointer's
// ray through the shot's camera meets the polygon's plane; on release the two edges at the vertex
// are snapped to the photo's line segments (the server's snap of the reprojected outline with the
// vertex moved) and the vertex goes where the snapped edges meet, as one `move_vertex` edit.
import type { Polygon, Vec2 } from "./api";
import type { PointerHandler } from "./input";
import { pointerOnPlane } from "./planemath";
import type { Viewport } from "./scene";
import type { ShotView } from "./shotview";
import type { Store } from "./store";

const SVG = "http://www.w3.org/2000/svg";
const GRAB_PX = 10; // CSS px from a handle that still grabs it

interface Drag {
  polygon: Polygon;
  vertex: number;
  /** The outline's pixels in the shot, the dragged vertex following the pointer. */
  pixels: Vec2[];
}

export class PhotoRefine implements PointerHandler {
  private readonly layer: SVGGElement;
  private drag: Drag | null = null;

  /** `busy`: another photo tool (a sketch under way) has the pointer. */
  constructor(private readonly view: ShotView, private readonly viewport: Viewport, private readonly store: Store,
    private readonly busy: () => boolean) {
    this.layer = view.layer("refine", 10);
    store.onModel(() => this.draw());
    view.onChange(() => this.draw());
    view.onLanded(() => this.draw());
  }

  /** The selected polygon's outline in the shot shown (pixels), when the shot sees all of it. */
  outline(polygon: Polygon): Vec2[] | null {
    const shot = this.view.shot;
    if (!shot || !this.view.landedAt) return null;
    const camera = this.viewport.camera;
    const pixels: Vec2[] = [];
    for (const corner of polygon.vertices3d) {
      const scene = this.viewport.toScene(corner);
      if (scene.clone().applyMatrix4(camera.matrixWorldInverse).z >= 0) return null; // behind the camera
      const { x, y } = this.viewport.screenOf(corner);
      pixels.push(this.view.pixelAt(x, y));
    }
    return pixels;
  }

  down(event: PointerEvent): boolean {
    const polygon = this.store.selectedPolygon();
    if (!polygon || this.busy()) return false;
    const pixels = this.outline(polygon);
    if (!pixels) return false;
    const distances = pixels.map((pixel) => {
      const { x, y } = this.view.clientOf(pixel);
      return Math.hypot(x - event.clientX, y - event.clientY);
    });
    const vertex = distances.indexOf(Math.min(...distances));
    if (!(distances[vertex] <= GRAB_PX)) return false;
    this.drag = { polygon, vertex, pixels };
    return true;
  }

  move(event: PointerEvent): void {
    if (!this.drag) return;
    this.drag.pixels[this.drag.vertex] = this.view.pixelAt(event.clientX, event.clientY);
    this.draw();
  }

  up(event: PointerEvent): void {
    const drag = this.drag;
    this.drag = null;
    if (!drag) return;
    drag.pixels[drag.vertex] = this.view.pixelAt(event.clientX, event.clientY);
    void this.commit(drag);
  }

  /** Snap the edges at the dragged vertex, then move it there on its plane. */
  private async commit({ polygon, vertex, pixels }: Drag): Promise<void> {
    const shot = this.view.shot;
    const plane = this.store.plane(polygon.plane);
    if (!shot || !plane) return;
    let target = pixels[vertex];
    let how = "not snapped";
    try {
      const snapped = await this.store.api.snapOnShot(shot.id, pixels);
      const before = (vertex - 1 + pixels.length) % pixels.length;
      if (snapped.snapped[before] || snapped.snapped[vertex]) {
        target = snapped.corners[vertex];
        how = snapped.snapped[before] && snapped.snapped[vertex] ? "both edges snapped" : "one edge snapped";
      }
    } catch (error) {
      how = `not snapped (${(error as Error).message})`;
    }
    const { x, y } = this.view.clientOf(target);
    const to = pointerOnPlane(this.viewport, plane, x, y);
    if (!to) {
      this.store.status("the pointer's ray runs along the polygon's plane: nothing moved", "error");
      this.draw();
      return;
    }
    if (await this.store.apply({ op: "move_vertex", polygon: polygon.id, ring: 0, vertex, to })) {
      this.store.status(`vertex ${vertex} of polygon ${polygon.id} moved in shot ${shot.id}: ${how}`);
    }
    this.draw();
  }

  /** Handles on the selected polygon's vertices and, while dragging, its outline as it would be. */
  draw(): void {
    this.layer.replaceChildren();
    const polygon = this.busy() ? undefined : this.store.selectedPolygon();
    const pixels = this.drag?.pixels ?? (polygon ? this.outline(polygon) : null);
    if (!pixels) return;
    if (this.drag) {
      const outline = document.createElementNS(SVG, "path");
      outline.setAttribute("d", pixels.map(([x, y], i) => `${i ? "L" : "M"}${x} ${y}`).join("") + "Z");
      outline.setAttribute("class", "shot-refine-outline");
      outline.setAttribute("vector-effect", "non-scaling-stroke");
      this.layer.append(outline);
    }
    pixels.forEach(([x, y], index) => {
      const handle = document.createElementNS(SVG, "circle");
      handle.setAttribute("cx", String(x));
      handle.setAttribute("cy", String(y));
      handle.setAttribute("r", "4");
      handle.setAttribute("class", "shot-refine-handle");
      handle.dataset.vertex = String(index);
      this.layer.append(handle);
    });
  }
}
