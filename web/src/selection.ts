// Picking: hover highlights the polygon under the pointer, a click selects on the server.
// A click on a polygon selects it (in plane view, those on the viewed plane first); clicking again
// on the same spot selects the next one behind (windows sit behind their wall); Shift+click selects
// the polygon's plane (all polygons on it); a click on cloud points well in front of any polygon
// selects their segment.
import type { PointerHandler } from "./input";
import type { Viewport } from "./scene";
import type { Store } from "./store";

const SAME_SPOT = 4; // px
/** Cloud points must lie this fraction of their distance in front of a polygon to be picked over it. */
export const SEGMENT_MARGIN = 0.05;

export class SelectionTool implements PointerHandler {
  hovered: number | null = null;
  private lastClick = { x: NaN, y: NaN };

  /** `viewedPlane`: the plane plane view shows (its polygons are picked first there), or null. */
  constructor(private readonly viewport: Viewport, private readonly store: Store, private readonly enabled: () => boolean,
              private readonly viewedPlane: () => number | null = () => null) {
    store.onModel(() => this.refresh());
  }

  /** Re-tint after the model or the hover changed. */
  refresh(): void {
    this.viewport.polygons.highlight(this.store.selectedPolygonIds(), this.hovered);
    this.viewport.cloud.highlight(this.store.selectedSegment()?.id ?? null);
    this.viewport.requestRender();
  }

  hover(event: PointerEvent): void {
    const id = this.viewport.pick(event.clientX, event.clientY)[0] ?? null;
    if (id === this.hovered) return;
    this.hovered = id;
    this.refresh();
  }

  click(event: PointerEvent): boolean {
    if (!this.enabled()) return false;
    const plane = this.viewedPlane();
    const all = this.viewport.pick(event.clientX, event.clientY);
    const onPlane = (id: number) => this.store.polygon(id)?.plane === plane;
    const hits = plane === null ? all : [...all.filter(onPlane), ...all.filter((id) => !onPlane(id))];
    const again = Math.hypot(event.clientX - this.lastClick.x, event.clientY - this.lastClick.y) < SAME_SPOT;
    this.lastClick = { x: event.clientX, y: event.clientY };
    if (hits.length && event.shiftKey) {
      const plane = this.store.polygon(hits[0])!.plane;
      void this.store.apply({ op: "select", kind: "plane", id: plane });
      return true;
    }
    // cloud points well in front of every polygon there (e.g. of a deleted wall) select their segment
    const segment = this.viewport.pickSegment(event.clientX, event.clientY, SEGMENT_MARGIN);
    if (!hits.length || segment !== undefined) {
      const selection = this.store.model?.selection ?? null;
      if (segment !== undefined && !(selection?.kind === "segment" && selection.id === segment)) {
        void this.store.apply({ op: "select", kind: "segment", id: segment });
      } else if (segment === undefined && selection) {
        void this.store.apply({ op: "select", kind: "polygon" });
      }
      return true;
    }
    const current = this.store.selectedPolygon()?.id;
    let next = hits[0];
    if (again && current !== undefined && hits.includes(current)) {
      next = hits[(hits.indexOf(current) + 1) % hits.length];
    }
    if (next !== current) void this.store.apply({ op: "select", kind: "polygon", id: next });
    return true;
  }
}
